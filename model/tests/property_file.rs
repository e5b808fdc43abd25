//! Property files: TOML `[[property]]` entries with located errors.

use platoon_model::error::Origin;
use platoon_model::property::*;
use platoon_model::PropertySource;

fn err(text: &str) -> platoon_model::ScenarioError {
    parse_property_file("props.toml", text).expect_err("should fail")
}

fn at(e: &platoon_model::ScenarioError, line: usize, column: usize) {
    assert_eq!(e.origin, Origin::File { line, column }, "{e}");
}

#[test]
fn reads_entries_and_they_resolve_against_a_model() {
    let text = "[[property]]\nname = \"close\"\nformula = \"always gap.car1 < 30\"\n\n[[property]]\nname = 'safe-and-close'\nformula = 'safe-distance and close'\n";
    let ps = parse_property_file("props.toml", text).unwrap();
    assert_eq!(
        ps,
        vec![
            PropertySource {
                name: "close".into(),
                formula: "always gap.car1 < 30".into()
            },
            PropertySource {
                name: "safe-and-close".into(),
                formula: "safe-distance and close".into()
            },
        ]
    );
    let m = platoon_model::load(
        "n.toml",
        include_str!("../../specs/paper/nominal.toml"),
        &[],
    )
    .unwrap();
    let p = resolve_in("safe-and-close", &m, &ps).unwrap();
    assert_eq!(p.atoms().len(), 4);
    assert_eq!(parse_property_file("empty.toml", "").unwrap(), vec![]);
    assert!(is_property_name("p-1_x") && !is_property_name("1p") && !is_property_name("a--b"));
    assert!(!is_property_name("a-") && !is_property_name("abs") && !is_property_name(""));
}

#[test]
fn errors_are_located_in_the_file() {
    let e = err("[[property]\nname = \"a\"\n");
    at(&e, 1, 12);
    assert!(
        e.to_string()
            .starts_with("props.toml:1:12: unclosed array table"),
        "{e}"
    );

    let e = err("[[property]]\nname = \"a\"\nformula = \"true\"\nformla = \"x\"\n");
    assert!(e.message.contains("unknown field `formla`"), "{e}");
    assert_eq!(e.help.as_deref(), Some("did you mean `formula`?"));
    at(&e, 4, 1);

    let e = err("propety = 1\n");
    assert_eq!(e.help.as_deref(), Some("did you mean `property`?"));
    let e = err("[[property]]\nname = \"a\"\nformula = \"true\"\nzzzzzzzz = 1\n");
    assert_eq!(
        e.help.as_deref(),
        Some("the fields allowed here are: name, formula")
    );

    let e = err("[[property]]\nname = \"a\"\n");
    assert!(e.message.contains("missing field `formula`"), "{e}");

    let e = err("[[property]]\nname = \"and\"\nformula = \"true\"\n");
    assert_eq!(e.message, "`and` is a keyword, not a property name");
    assert_eq!(e.field.as_deref(), Some("property[1].name"));
    at(&e, 2, 8);

    let e = err("[[property]]\nname = \"my prop\"\nformula = \"true\"\n");
    assert_eq!(e.message, "`my prop` is not a property name");
    assert!(e
        .help
        .as_deref()
        .unwrap()
        .contains("so that other formulas can refer to it"));

    let e = err("[[property]]\nname = \"no-collision\"\nformula = \"true\"\n");
    assert_eq!(e.message, "`no-collision` is a built-in property");
    assert_eq!(e.help.as_deref(), Some("give your property another name"));

    let e = err("[[property]]\nname = \"a\"\nformula = \"true\"\n[[property]]\nname = \"a\"\nformula = \"false\"\n");
    assert_eq!(e.message, "two properties are named `a`");
    assert_eq!(e.field.as_deref(), Some("property[2].name"));
    at(&e, 5, 8);

    // Formula errors point at their column inside the file.
    let e = err("[[property]]\nname = \"a\"\nformula = \"always (gap.car1 > 0\"\n");
    assert_eq!(e.field.as_deref(), Some("property[1].formula"));
    assert!(
        e.message
            .contains("expected `)` to close the `(` at column 8"),
        "{e}"
    );
    at(&e, 3, 32);
    let e = err("[[property]]\nname = \"a\"\nformula = 'x > 0 && y > 0'\n");
    assert_eq!(e.help.as_deref(), Some("write `and`"));
    at(&e, 3, 18);
    // With escapes the text differs from the file: the string's start.
    let e = err("[[property]]\nname = \"a\"\nformula = \"\\u0078 > 0 &&\"\n");
    at(&e, 3, 11);
}
