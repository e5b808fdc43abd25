//! modelDescription.xml for a [`FmuSpec`] (FMI 2.0, Co-Simulation), in the
//! element order of fmi2ModelDescription.xsd.

use crate::spec::{Causality, FmuSpec, Initial, Value, Var, VarType};
use std::fmt::Write;

/// Escapes text for an XML attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// A double as XML Schema writes it, round-tripping exactly.
fn real(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.into()
    } else {
        format!("{x:?}")
    }
}

/// The base-unit exponents of the units our variables use.
const UNITS: [(&str, &str); 6] = [
    ("m", r#"m="1""#),
    ("m/s", r#"m="1" s="-1""#),
    ("m/s2", r#"m="1" s="-2""#),
    ("s", r#"s="1""#),
    ("Hz", r#"s="-1""#),
    ("rad", r#"rad="1""#),
];

/// modelDescription.xml of `spec`, its binary named `model_identifier`.
pub fn model_description(spec: &FmuSpec, model_identifier: &str) -> String {
    let mut x = String::new();
    root_and_cosimulation(&mut x, spec, model_identifier);
    unit_definitions(&mut x, spec);
    type_definitions(&mut x, spec);
    log_categories(&mut x);
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        real(spec.stop),
        real(spec.h)
    );
    model_variables(&mut x, spec);
    model_structure(&mut x, spec);
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// The XML declaration, the opening root element and `<CoSimulation>`.
fn root_and_cosimulation(x: &mut String, spec: &FmuSpec, model_identifier: &str) {
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="platoon {}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        escape(&spec.model_name),
        spec.guid(),
        escape(&spec.description),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="false" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#,
        escape(model_identifier)
    );
}

/// `<UnitDefinitions>` of the units the variables use (none when none do).
fn unit_definitions(x: &mut String, spec: &FmuSpec) {
    let used: Vec<&str> = UNITS
        .iter()
        .map(|u| u.0)
        .filter(|u| spec.vars.iter().any(|v| v.unit == Some(*u)))
        .collect();
    if !used.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for (name, base) in UNITS.iter().filter(|u| used.contains(&u.0)) {
            let _ = writeln!(
                x,
                r#"    <Unit name="{}"><BaseUnit {base}/></Unit>"#,
                escape(name)
            );
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
}

/// `<TypeDefinitions>`: each enumeration type the variables use, once.
fn type_definitions(x: &mut String, spec: &FmuSpec) {
    let mut enums = Vec::new();
    for v in &spec.vars {
        if let VarType::Enum(e) = v.ty {
            if !enums
                .iter()
                .any(|x: &&crate::spec::EnumType| x.name == e.name)
            {
                enums.push(e);
            }
        }
    }
    if !enums.is_empty() {
        let _ = writeln!(x, "  <TypeDefinitions>");
        for e in enums {
            let _ = writeln!(x, r#"    <SimpleType name="{}">"#, escape(e.name));
            let _ = writeln!(x, "      <Enumeration>");
            for (name, value, d) in e.items {
                let _ = writeln!(
                    x,
                    r#"        <Item name="{}" value="{value}" description="{}"/>"#,
                    escape(name),
                    escape(d)
                );
            }
            let _ = writeln!(x, "      </Enumeration>");
            let _ = writeln!(x, "    </SimpleType>");
        }
        let _ = writeln!(x, "  </TypeDefinitions>");
    }
}

fn log_categories(x: &mut String) {
    let _ = writeln!(x, "  <LogCategories>");
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusWarning" description="warnings"/>"#
    );
    let _ = writeln!(
        x,
        r#"    <Category name="logStatusError" description="errors"/>"#
    );
    let _ = writeln!(
        x,
        r#"    <Category name="logAll" description="every call (debug logging)"/>"#
    );
    let _ = writeln!(x, "  </LogCategories>");
}

/// `<ModelVariables>`: one `<ScalarVariable>` per variable, value reference = index.
fn model_variables(x: &mut String, spec: &FmuSpec) {
    let _ = writeln!(x, "  <ModelVariables>");
    for (vr, v) in spec.vars.iter().enumerate() {
        scalar_variable(x, vr, v);
    }
    let _ = writeln!(x, "  </ModelVariables>");
}

fn scalar_variable(x: &mut String, vr: usize, v: &Var) {
    let _ = write!(
        x,
        r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{}" variability="{}""#,
        escape(&v.name),
        escape(&v.description),
        v.causality.name(),
        v.variability.name()
    );
    if let Some(i) = v.initial {
        let _ = write!(x, r#" initial="{}""#, i.name());
    }
    let _ = write!(x, ">");
    let start = match v.start {
        Some(Value::Real(r)) => format!(r#" start="{}""#, real(r)),
        Some(Value::Int(i)) => format!(r#" start="{i}""#),
        Some(Value::Bool(b)) => format!(r#" start="{b}""#),
        None => String::new(),
    };
    let unit = v
        .unit
        .map(|u| format!(r#" unit="{}""#, escape(u)))
        .unwrap_or_default();
    let _ = match v.ty {
        VarType::Real => write!(x, "<Real{unit}{start}/>"),
        VarType::Integer => write!(x, "<Integer{start}/>"),
        VarType::Boolean => write!(x, "<Boolean{start}/>"),
        VarType::Enum(e) => write!(
            x,
            r#"<Enumeration declaredType="{}"{start}/>"#,
            escape(e.name)
        ),
    };
    let _ = writeln!(x, "</ScalarVariable>");
}

/// `<ModelStructure>`: the outputs, and the initial unknowns with their dependencies.
fn model_structure(x: &mut String, spec: &FmuSpec) {
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs: Vec<usize> = (0..spec.vars.len())
        .filter(|&i| spec.vars[i].causality == Causality::Output)
        .collect();
    if !outputs.is_empty() {
        // No output depends on an input at a communication point: every unit is
        // one step late (model.md, jacobi), so dependencies are empty.
        let _ = writeln!(x, "    <Outputs>");
        for i in &outputs {
            let _ = writeln!(x, r#"      <Unknown index="{}" dependencies=""/>"#, i + 1);
        }
        let _ = writeln!(x, "    </Outputs>");
    }
    let initial: Vec<usize> = outputs
        .iter()
        .copied()
        .filter(|&i| spec.vars[i].initial == Some(Initial::Calculated))
        .collect();
    if !initial.is_empty() {
        let _ = writeln!(x, "    <InitialUnknowns>");
        for i in initial {
            match &spec.vars[i].depends {
                Some(deps) => {
                    let mut idx: Vec<usize> = deps
                        .iter()
                        .filter_map(|d| spec.index(d))
                        .map(|j| j + 1)
                        .collect();
                    idx.sort_unstable();
                    let list: Vec<String> = idx.iter().map(|j| j.to_string()).collect();
                    let _ = writeln!(
                        x,
                        r#"      <Unknown index="{}" dependencies="{}"/>"#,
                        i + 1,
                        list.join(" ")
                    );
                }
                None => {
                    let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
                }
            }
        }
        let _ = writeln!(x, "    </InitialUnknowns>");
    }
    let _ = writeln!(x, "  </ModelStructure>");
}
