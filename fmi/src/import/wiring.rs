//! How values flow between instances: every output an instance gives
//! ([`Outputs`], fetched in one call per type), every input it takes
//! ([`Inputs`], fed from a [`Src`]), and the attacks that reroute a
//! connection ([`NativeAttack`]). `load` resolves port names ([`Vars`]) and
//! builds these; the master only reads and writes their values.

use super::fmu::{self, Instance, VarKind};
use super::suggest;
use super::{AttackSpec, Coe, Column, PortName};
use crate::Error;
use platoon_model::attack::{Automaton, Timing};
use std::collections::BTreeMap;

/// Where a value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Src {
    /// Output slot `slot` (of wire type `kind`) of instance `inst`.
    Out {
        inst: usize,
        kind: VarKind,
        slot: usize,
    },
    Attack(usize),
}

/// The outputs of one instance, fetched in one call per type.
#[derive(Default)]
pub(super) struct Outputs {
    pub(super) real_vr: Vec<u32>,
    /// Variable names of the Real outputs (for errors).
    pub(super) real_name: Vec<String>,
    pub(super) real: Vec<f64>,
    pub(super) int_vr: Vec<u32>,
    pub(super) int: Vec<i32>,
    pub(super) bool_vr: Vec<u32>,
    pub(super) boolean: Vec<i32>,
}

/// The inputs of one instance, set in one call per type.
#[derive(Default)]
pub(super) struct Inputs {
    pub(super) real_vr: Vec<u32>,
    pub(super) real_src: Vec<Src>,
    pub(super) real: Vec<f64>,
    pub(super) int_vr: Vec<u32>,
    pub(super) int_src: Vec<Src>,
    pub(super) int: Vec<i32>,
    pub(super) bool_vr: Vec<u32>,
    pub(super) bool_src: Vec<Src>,
    pub(super) boolean: Vec<i32>,
}

pub(super) struct NativeAttack {
    pub(super) spec: AttackSpec,
    pub(super) automaton: Automaton,
    pub(super) input: Src,
    pub(super) output: f64,
}

/// The source of output (instance, value reference, wire type).
pub(super) type OutSrc = BTreeMap<(usize, u32, VarKind), Src>;
/// What feeds each input (instance, variable name), and the output it
/// comes from in the multi-model.
pub(super) type Feeds = BTreeMap<(usize, String), (Src, PortName)>;
/// The variable of each fed input (instance, variable name).
pub(super) type InputVars = BTreeMap<(usize, String), fmu::ScalarVar>;

/// Resolves `{Key}.instance.port` names to the instances' variables.
pub(super) struct Vars<'a> {
    /// `(key, instance)` of every instance, in instance order.
    pub labels: &'a [(String, String)],
    pub instances: &'a [Instance],
}

impl Vars<'_> {
    fn index_of(&self, p: &PortName) -> Option<usize> {
        self.labels
            .iter()
            .position(|(k, i)| *k == p.key && *i == p.instance)
    }

    /// The instance and variable `p` names; its causality must be one of
    /// `want` (any when empty), `role` names it in errors.
    pub fn var(
        &self,
        p: &PortName,
        want: &[&str],
        role: &str,
    ) -> Result<(usize, fmu::ScalarVar), Error> {
        let i = self
            .index_of(p)
            .ok_or_else(|| Error::new(format!("`{p}`: no instance {}", p.label()), None))?;
        let md = &self.instances[i].md;
        let v = md.var(&p.port).ok_or_else(|| {
            let mut names: Vec<&str> = md.vars.iter().map(|v| v.name.as_str()).collect();
            names.sort();
            Error::new(
                format!(
                    "`{p}`: {} ({}) has no variable `{}`",
                    p.label(),
                    md.model_name,
                    p.port
                ),
                suggest(&p.port, names.iter().copied())
                    .or_else(|| Some(format!("its variables: {}", names.join(", ")))),
            )
        })?;
        if !want.is_empty() && !want.contains(&v.causality.as_str()) {
            return Err(Error::new(
                format!(
                    "`{p}` is a {} variable; a connection's {role} must be {}",
                    v.causality,
                    want.join(" or ")
                ),
                None,
            ));
        }
        Ok((i, v.clone()))
    }
}

/// Every output of every instance (each is fetched, and logged as Maestro
/// does), the results' columns and where each output is read from.
pub(super) fn outputs(instances: &[Instance]) -> (Vec<Outputs>, Vec<(Column, Src)>, OutSrc) {
    let mut outputs: Vec<Outputs> = (0..instances.len()).map(|_| Outputs::default()).collect();
    let mut columns: Vec<(Column, Src)> = vec![];
    let mut out_src: BTreeMap<(usize, u32, VarKind), Src> = BTreeMap::new();
    for (i, inst) in instances.iter().enumerate() {
        for v in inst.md.vars.iter().filter(|v| v.causality == "output") {
            let o = &mut outputs[i];
            let kind = v.kind.wire();
            let slot = match kind {
                VarKind::Real => {
                    o.real_vr.push(v.vr);
                    o.real_name.push(v.name.clone());
                    o.real.push(0.0);
                    o.real.len() - 1
                }
                VarKind::Integer => {
                    o.int_vr.push(v.vr);
                    o.int.push(0);
                    o.int.len() - 1
                }
                VarKind::Boolean => {
                    o.bool_vr.push(v.vr);
                    o.boolean.push(0);
                    o.boolean.len() - 1
                }
                _ => continue,
            };
            let src = Src::Out {
                inst: i,
                kind,
                slot,
            };
            out_src.insert((i, v.vr, kind), src);
            columns.push((
                Column {
                    name: format!("{}.{}", inst.label, v.name),
                    kind: v.kind,
                },
                src,
            ));
        }
    }
    (outputs, columns, out_src)
}

/// Inputs and where each is fed from, by the multi-model's connections.
pub(super) fn connections(
    mm: &super::MultiModel,
    vars: &Vars,
    out_src: &OutSrc,
) -> Result<(Feeds, InputVars), Error> {
    let mut feeds: BTreeMap<(usize, String), (Src, PortName)> = BTreeMap::new();
    let mut input_vars: BTreeMap<(usize, String), fmu::ScalarVar> = BTreeMap::new();
    for (from, targets) in &mm.connections {
        let (fi, fv) = vars.var(from, &["output"], "source")?;
        let src = *out_src.get(&(fi, fv.vr, fv.kind.wire())).ok_or_else(|| {
            Error::new(
                format!(
                    "`{from}` is a {} output; connections carry Real, Integer and Boolean values",
                    fv.kind.name()
                ),
                None,
            )
        })?;
        for to in targets {
            let (ti, tv) = vars.var(to, &["input"], "target")?;
            if tv.kind.wire() != fv.kind.wire() {
                return Err(Error::new(
                    format!(
                        "`{from}` ({}) cannot feed `{to}` ({})",
                        fv.kind.name(),
                        tv.kind.name()
                    ),
                    None,
                ));
            }
            if let Some((_, other)) = feeds.get(&(ti, tv.name.clone())) {
                return Err(Error::new(
                    format!("`{to}` is fed twice: by `{other}` and by `{from}`"),
                    None,
                ));
            }
            feeds.insert((ti, tv.name.clone()), (src, from.clone()));
            input_vars.insert((ti, tv.name.clone()), tv);
        }
    }
    Ok((feeds, input_vars))
}

/// Attacks: reroute one existing connection each, natively (the attack's
/// output becomes a column).
pub(super) fn reroute_attacks(
    attacks: &[AttackSpec],
    coe: Coe,
    vars: &Vars,
    out_src: &OutSrc,
    feeds: &mut Feeds,
    columns: &mut Vec<(Column, Src)>,
) -> Result<Vec<NativeAttack>, Error> {
    let mut native: Vec<NativeAttack> = vec![];
    for a in attacks {
        let from = PortName::parse(&a.from)?;
        let to = PortName::parse(&a.to)?;
        let (fi, fv) = vars.var(&from, &["output"], "source")?;
        let (ti, tv) = vars.var(&to, &["input"], "target")?;
        if fv.kind != VarKind::Real {
            return Err(Error::new(
                format!("attack on `{from}`: only Real connections can be attacked"),
                None,
            ));
        }
        let Some((cur, cur_from)) = feeds.get(&(ti, tv.name.clone())).cloned() else {
            return Err(Error::new(
                format!(
                    "attack {} -> {}: `{to}` is not connected in the multi-model",
                    a.from, a.to
                ),
                Some("attack an existing connection (see \"connections\" in mm.json)".to_string()),
            ));
        };
        // Fed by `from` directly, or through earlier attacks on the same link.
        let original = out_src.get(&(fi, fv.vr, VarKind::Real)).copied();
        let ok =
            Some(cur) == original || matches!(cur, Src::Attack(k) if native[k].spec.from == a.from);
        if !ok {
            return Err(Error::new(
                format!(
                    "there is no connection {} -> {}: `{to}` is fed by `{cur_from}`",
                    a.from, a.to
                ),
                Some(format!(
                    "attack an existing connection, e.g. \"{cur_from} -> {to}\""
                )),
            ));
        }
        let j = native.len();
        let timing = Timing {
            kind: a.kind,
            semantics: a.semantics,
            attack_time: a.attack_time,
            period: a.period,
            end: a.end.unwrap_or(coe.end),
            h: coe.h,
        };
        native.push(NativeAttack {
            spec: a.clone(),
            automaton: Automaton::new(timing),
            input: cur,
            output: 0.0,
        });
        feeds.insert((ti, tv.name.clone()), (Src::Attack(j), from.clone()));
        columns.push((
            Column {
                name: format!("{{{}}}.{}.output", a.name, a.name),
                kind: VarKind::Real,
            },
            Src::Attack(j),
        ));
    }
    Ok(native)
}

/// The inputs of every instance, in one list per wire type.
pub(super) fn inputs(instances: usize, feeds: &Feeds, input_vars: &InputVars) -> Vec<Inputs> {
    let mut inputs: Vec<Inputs> = (0..instances).map(|_| Inputs::default()).collect();
    for ((ti, name), (src, _)) in feeds {
        let v = &input_vars[&(*ti, name.clone())];
        let inp = &mut inputs[*ti];
        match v.kind.wire() {
            VarKind::Real => {
                inp.real_vr.push(v.vr);
                inp.real_src.push(*src);
                inp.real.push(0.0);
            }
            VarKind::Integer => {
                inp.int_vr.push(v.vr);
                inp.int_src.push(*src);
                inp.int.push(0);
            }
            _ => {
                inp.bool_vr.push(v.vr);
                inp.bool_src.push(*src);
                inp.boolean.push(0);
            }
        }
    }
    inputs
}
