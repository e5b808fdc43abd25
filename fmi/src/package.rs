//! Writing FMUs (zip: modelDescription.xml, `binaries/linux64/<id>.so`,
//! resources/) and INTO-CPS multi-models of them.

use crate::export::{Resource, RESOURCE_FILE};
use crate::spec::{self, FmuSpec, Kind};
use crate::Error;
use platoon_model::{AttackValue, InPort, Integrator, Layout, Master, Model, Shape};
use serde_json::{json, Map, Value as Json};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Overrides where the FMU binary is taken from.
pub const LIB_ENV: &str = "PLATOON_FMI_LIB";
/// The cdylib cargo builds from this crate.
pub const LIB_NAME: &str = "libplatoon_fmi.so";

/// Where the FMU binary is looked for: `$PLATOON_FMI_LIB`, else next to the
/// running executable, its `deps/` folder (cargo puts a dependency's cdylib
/// there) and its parent (for test and bench executables inside `deps/`).
pub fn library_candidates() -> Vec<PathBuf> {
    if let Some(p) = std::env::var_os(LIB_ENV) {
        return vec![PathBuf::from(p)];
    }
    let mut c = vec![];
    if let Ok(exe) = std::env::current_exe() {
        if let Some(dir) = exe.parent() {
            c.push(dir.join(LIB_NAME));
            c.push(dir.join("deps").join(LIB_NAME));
            if let Some(up) = dir.parent() {
                c.push(up.join(LIB_NAME));
            }
        }
    }
    c
}

pub fn locate_library() -> Result<PathBuf, Error> {
    let candidates = library_candidates();
    // Cargo refreshes deps/ on every build but the copy beside the executable
    // only when the crate itself is built: take the newest.
    candidates
        .iter()
        .filter_map(|p| Some((std::fs::metadata(p).ok()?.modified().ok()?, p)))
        .filter(|(_, p)| p.is_file())
        .max_by_key(|(t, _)| *t)
        .map(|(_, p)| p.clone())
        .ok_or_else(|| {
            let list: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
            Error::new(
                format!(
                    "cannot find the FMU binary {LIB_NAME}; looked for {}",
                    if list.is_empty() { "nothing (no executable path)".to_string() } else { list.join(", ") }
                ),
                Some(format!(
                    "build it with `cargo build -p platoon-fmi` (it lands in target/<profile>/deps/), or point {LIB_ENV} at it"
                )),
            )
        })
}

/// A C identifier from a file stem (the modelIdentifier names the .so).
pub fn identifier_from(out: &Path, kind: Kind) -> String {
    let stem = out
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(kind.identifier());
    let mut id: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    id
}

/// Writes a zip of `(name, bytes)` entries to `out` (via `out.partial`, renamed
/// into place). Large entries are stored uncompressed in debug builds, where
/// deflate is slow.
pub fn write_zip(out: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), Error> {
    let tmp = PathBuf::from(format!("{}.partial", out.display()));
    let io = |e: std::io::Error| Error::new(format!("cannot write {}: {e}", out.display()), None);
    let zerr =
        |e: zip::result::ZipError| Error::new(format!("cannot write {}: {e}", out.display()), None);
    {
        let file = std::fs::File::create(&tmp).map_err(io)?;
        let mut z = zip::ZipWriter::new(std::io::BufWriter::new(file));
        for (name, data) in entries {
            let method = if cfg!(debug_assertions) && data.len() > 1 << 20 {
                zip::CompressionMethod::Stored
            } else {
                zip::CompressionMethod::Deflated
            };
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(method)
                .unix_permissions(0o644)
                .large_file(data.len() >= u32::MAX as usize);
            z.start_file(name.as_str(), opts).map_err(zerr)?;
            z.write_all(data).map_err(io)?;
        }
        z.finish().map_err(zerr)?.flush().map_err(io)?;
    }
    std::fs::rename(&tmp, out).map_err(io)
}

/// Writes one FMU: modelDescription.xml, the binary, and resources/.
pub fn write_fmu(
    spec: &FmuSpec,
    model_identifier: &str,
    lib: &Path,
    out: &Path,
) -> Result<(), Error> {
    let so = std::fs::read(lib).map_err(|e| {
        Error::new(
            format!("cannot read the FMU binary {}: {e}", lib.display()),
            None,
        )
    })?;
    let xml = crate::xml::model_description(spec, model_identifier);
    let resource = Resource {
        kind: spec.kind,
        scenario: spec.scenario.as_ref().map(|_| "scenario.toml".to_string()),
        source: spec.scenario.as_ref().map(|s| s.source.clone()),
        sets: match &spec.scenario {
            Some(s) => s.sets.clone(),
            None => spec.overrides.clone(),
        },
    };
    let res_json = serde_json::to_string_pretty(&resource).unwrap_or_default();
    let mut entries = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (format!("binaries/linux64/{model_identifier}.so"), so),
        (format!("resources/{RESOURCE_FILE}"), res_json.into_bytes()),
    ];
    if let Some(s) = &spec.scenario {
        entries.push((
            "resources/scenario.toml".to_string(),
            s.text.clone().into_bytes(),
        ));
    }
    write_zip(out, &entries)
}

/// The unit instance and port that hold output `o` of the model, INTO-CPS style.
fn output_port(m: &Model, o: usize) -> String {
    let l = m.layout;
    let n = l.followers;
    match o {
        Layout::LEADER_X => "{Leader}.leader.x".into(),
        Layout::LEADER_V => "{Leader}.leader.v".into(),
        Layout::LEADER_A => "{Leader}.leader.a".into(),
        o if o < 3 + 2 * n => {
            let i = (o - 3) / 2;
            format!(
                "{{Car}}.car{}.{}",
                i + 1,
                if (o - 3) % 2 == 0 { "x" } else { "v" }
            )
        }
        o if o < 3 + 3 * n => format!("{{Cacc}}.cacc{}.accdes", o - 3 - 2 * n + 1),
        o => format!(
            "{{Attack}}.{}.output",
            instance_name(&m.attacks[o - 3 - 3 * n].name)
        ),
    }
}

fn input_port(m: &Model, p: InPort) -> String {
    match p {
        InPort::CarAccel(i) => format!("{{Car}}.car{}.accel", i + 1),
        InPort::Cacc(i, s) => format!("{{Cacc}}.cacc{}.{}", i + 1, platoon_model::CACC_INPUTS[s]),
        InPort::Attack(j) => format!("{{Attack}}.{}.input", instance_name(&m.attacks[j].name)),
    }
}

/// An instance name INTO-CPS accepts (no dots or braces).
pub fn instance_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn enum_value(e: &spec::EnumType, item: &str) -> Json {
    json!(e.value(item).unwrap_or(e.items[0].1))
}

fn integrator(i: Integrator) -> Json {
    enum_value(&spec::INTEGRATOR, i.name())
}

/// The one value of a parameter a multi-model sets; `what` names it in errors.
fn point(x: platoon_model::Param, what: &str) -> Result<f64, Error> {
    x.point().ok_or_else(|| {
        Error::new(
            format!(
                "{what} is a range [{}, {}]; a multi-model needs one value",
                x.lo(),
                x.hi()
            ),
            Some(format!("give a number, e.g. --set {what}=...")),
        )
    })
}

/// The INTO-CPS multi-model (mm.json) and co-simulation configuration
/// (coe.json) of a scenario, wired as the scenario wires its units.
pub fn multimodel_json(m: &Model) -> Result<(Json, Json), Error> {
    check_jacobi(m)?;
    check_unit_fmus(m)?;
    let mut p = Map::new();
    leader_parameters(m, &mut p)?;
    for i in 0..m.cars.len() {
        follower_parameters(m, i, &mut p)?;
    }
    attack_parameters(m, &mut p)?;
    let mm = json!({ "fmus": fmus(m), "connections": connections(m), "parameters": p });
    let coe = json!({
        "startTime": 0.0,
        "endTime": m.horizon(),
        "multimodel_path": "mm.json",
        "algorithm": { "type": "fixed-step", "size": m.h },
        "parallelSimulation": false,
        "stabalizationEnabled": false,
        "global_absolute_tolerance": 0.0,
        "global_relative_tolerance": 0.01,
        "loggingOn": false,
        "visible": false,
    });
    Ok((mm, coe))
}

/// INTO-CPS's fixed-step master is Jacobi: other masters are refused.
fn check_jacobi(m: &Model) -> Result<(), Error> {
    if m.master != Master::Jacobi {
        return Err(Error::new(
            format!(
                "scenario {} uses the {} master; INTO-CPS's fixed-step master (and `platoon cosim`) is Jacobi",
                m.name,
                m.master.name()
            ),
            Some("set master = \"jacobi\" (or --set master=jacobi) to export it as a multi-model".into()),
        ));
    }
    Ok(())
}

/// The unit FMUs are the authors' units: point-mass cars and Rajamani's CACC.
fn check_unit_fmus(m: &Model) -> Result<(), Error> {
    let plexe = m.layout.engine
        || m.caccs
            .iter()
            .any(|c| c.law.kind() != platoon_model::ControllerKind::Rajamani);
    if plexe {
        return Err(Error::new(
            format!(
                "scenario {} uses {} with controllers {}; the unit FMUs are the authors' point-mass cars and Rajamani CACC",
                m.name,
                if m.layout.engine { "Plexe's vehicles" } else { "point-mass cars" },
                m.controller_kinds().join(", ")
            ),
            Some("export the whole scenario as one FMU with `platoon fmu platoon`".into()),
        ));
    }
    Ok(())
}

/// mm.json's "fmus": the unit FMUs the scenario uses.
fn fmus(m: &Model) -> Map<String, Json> {
    let mut fmus = Map::new();
    fmus.insert("{Leader}".into(), json!("Leader.fmu"));
    fmus.insert("{Car}".into(), json!("Car.fmu"));
    fmus.insert("{Cacc}".into(), json!("Cacc.fmu"));
    if !m.attacks.is_empty() {
        fmus.insert("{Attack}".into(), json!("Attack.fmu"));
    }
    fmus
}

/// mm.json's "connections": every unit input from the output the scenario wires to it.
fn connections(m: &Model) -> Map<String, Json> {
    let mut conns: Map<String, Json> = Map::new();
    let mut connect = |from: String, to: String| {
        if let Json::Array(a) = conns.entry(from).or_insert_with(|| json!([])) {
            a.push(json!(to));
        }
    };
    for i in 0..m.cars.len() {
        connect(
            output_port(m, m.car_accel[i] as usize),
            input_port(m, InPort::CarAccel(i)),
        );
        for s in 0..8 {
            connect(
                output_port(m, m.caccs[i].inputs[s] as usize),
                input_port(m, InPort::Cacc(i, s)),
            );
        }
    }
    for (j, a) in m.attacks.iter().enumerate() {
        connect(
            output_port(m, a.input as usize),
            input_port(m, InPort::Attack(j)),
        );
    }
    conns
}

/// The leader's parameters: start, profile, integrator, step.
fn leader_parameters(m: &Model, p: &mut Map<String, Json>) -> Result<(), Error> {
    let l = &m.leader;
    p.insert(
        "{Leader}.leader.x0".into(),
        json!(point(l.x0, "leader.x0")?),
    );
    p.insert(
        "{Leader}.leader.v0".into(),
        json!(point(l.v0, "leader.v0")?),
    );
    match &l.profile.shape {
        Shape::Sine { frequency, phase } => {
            p.insert(
                "{Leader}.leader.profile".into(),
                enum_value(&spec::PROFILE, "sine"),
            );
            p.insert("{Leader}.leader.frequency".into(), json!(frequency));
            p.insert("{Leader}.leader.phase".into(), json!(phase));
            p.insert(
                "{Leader}.leader.amplitude".into(),
                json!(point(l.profile.amplitude, "leader.profile.amplitude")?),
            );
        }
        Shape::Zero => {
            p.insert(
                "{Leader}.leader.profile".into(),
                enum_value(&spec::PROFILE, "constant"),
            );
        }
        Shape::Piecewise { .. } => {
            return Err(Error::new(
                "the leader FMU has no piecewise profile",
                Some("export the whole scenario as one FMU with `platoon fmu platoon`".to_string()),
            ))
        }
    }
    p.insert(
        "{Leader}.leader.offset".into(),
        json!(point(l.profile.offset, "leader.profile.offset")?),
    );
    p.insert(
        "{Leader}.leader.integrator".into(),
        integrator(m.integrator),
    );
    p.insert("{Leader}.leader.step_size".into(), json!(m.h));
    Ok(())
}

/// Follower `i`'s parameters: its car's, then its controller's.
fn follower_parameters(m: &Model, i: usize, p: &mut Map<String, Json>) -> Result<(), Error> {
    let c = &m.cars[i];
    let k = format!("{{Car}}.car{}", i + 1);
    p.insert(
        format!("{k}.x0"),
        json!(point(c.x0, &format!("car{}.x0", i + 1))?),
    );
    p.insert(
        format!("{k}.v0"),
        json!(point(c.v0, &format!("car{}.v0", i + 1))?),
    );
    p.insert(format!("{k}.integrator"), integrator(m.integrator));
    p.insert(format!("{k}.step_size"), json!(m.h));
    if let Some((lo, hi)) = m.limits {
        p.insert(format!("{k}.limits"), json!(true));
        p.insert(format!("{k}.accel_min"), json!(lo));
        p.insert(format!("{k}.accel_max"), json!(hi));
    }
    let k = format!("{{Cacc}}.cacc{}", i + 1);
    let Some(g) = m.caccs[i].law.rajamani() else {
        return Err(Error::new(
            format!("cacc{} is not Rajamani's CACC", i + 1),
            None,
        ));
    };
    let prec = m.precision.name();
    p.insert(format!("{k}.precision"), enum_value(&spec::PRECISION, prec));
    p.insert(
        format!("{k}.gains"),
        enum_value(&spec::GAIN_FORM, "compiled"),
    );
    for (n, a) in g.a.iter().enumerate() {
        p.insert(format!("{k}.a{}", n + 1), json!(a));
    }
    p.insert(format!("{k}.len"), json!(g.len));
    p.insert(format!("{k}.d"), json!(g.d));
    Ok(())
}

/// Each attack's parameters (a constant value only: the attack FMU adds one).
fn attack_parameters(m: &Model, p: &mut Map<String, Json>) -> Result<(), Error> {
    for a in &m.attacks {
        if a.shape != platoon_model::AttackShape::Offset {
            return Err(Error::new(
                format!(
                    "{} is a {}; the attack FMU adds one constant value",
                    a.name,
                    a.shape.name()
                ),
                Some("export the whole scenario as one FMU with `platoon fmu platoon`".into()),
            ));
        }
        let k = format!("{{Attack}}.{}", instance_name(&a.name));
        let value = match &a.value {
            AttackValue::Const(v) => point(*v, &format!("{}.value", a.name))?,
            _ => {
                return Err(Error::new(
                    format!(
                        "{} has a value per step; the attack FMU adds one constant value",
                        a.name
                    ),
                    None,
                ))
            }
        };
        let t = a.timing;
        p.insert(
            format!("{k}.attack_time"),
            json!(point(a.attack_time, &format!("{}.attack_time", a.name))?),
        );
        p.insert(format!("{k}.attack_value"), json!(value));
        p.insert(format!("{k}.step_size"), json!(m.h));
        p.insert(
            format!("{k}.kind"),
            enum_value(&spec::ATTACK_KIND, t.kind.name()),
        );
        p.insert(
            format!("{k}.semantics"),
            enum_value(&spec::ATTACK_SEMANTICS, t.semantics.name()),
        );
        p.insert(format!("{k}.period"), json!(t.period));
        p.insert(format!("{k}.end"), json!(t.end));
    }
    Ok(())
}

/// Writes the unit FMUs, mm.json and coe.json of a scenario into `dir`.
pub fn write_multimodel(m: &Model, lib: &Path, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let (mm, coe) = multimodel_json(m)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::new(format!("cannot create {}: {e}", dir.display()), None))?;
    let mut written = vec![];
    let mut kinds = vec![Kind::Leader, Kind::Car, Kind::Cacc];
    if !m.attacks.is_empty() {
        kinds.push(Kind::Attack);
    }
    for k in kinds {
        let spec = spec::unit(k).ok_or_else(|| Error::new("internal: no spec", None))?;
        let out = dir.join(format!("{}.fmu", k.identifier()));
        write_fmu(&spec, k.identifier(), lib, &out)?;
        written.push(out);
    }
    for (name, v) in [("mm.json", &mm), ("coe.json", &coe)] {
        let out = dir.join(name);
        let text = serde_json::to_string_pretty(v).unwrap_or_default();
        std::fs::write(&out, text + "\n")
            .map_err(|e| Error::new(format!("cannot write {}: {e}", out.display()), None))?;
        written.push(out);
    }
    Ok(written)
}
