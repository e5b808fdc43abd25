//! The master: Maestro's fixed-step Jacobi algorithm over the loaded
//! instances (the order of calls is in the `import` module's doc), with the native
//! attacks stepped between.

use super::fmu::VarKind;
use super::wiring::Src;
use super::{platoon, start, Column, Cosim, CosimError, Sink};
use crate::Error;
use platoon_model::Model;
use platoon_sim::Summary;
use serde_json::Value as Json;

impl Cosim {
    pub fn columns(&self) -> Vec<Column> {
        self.columns.iter().map(|c| c.0.clone()).collect()
    }

    pub fn instances(&self) -> Vec<(String, String)> {
        self.instances
            .iter()
            .map(|i| (i.label.clone(), i.md.model_name.clone()))
            .collect()
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn step_index(&self) -> usize {
        self.k
    }

    /// Sets one variable of instance `i`; `what` names it in errors ("parameter").
    fn set_param(&mut self, i: usize, port: &str, val: &Json, what: &str) -> Result<(), Error> {
        let inst = &mut self.instances[i];
        let v = inst
            .md
            .var(port)
            .cloned()
            .ok_or_else(|| Error::new("internal: lost variable", None))?;
        let label = inst.label.clone();
        let bad = |want: &str| {
            Error::new(
                format!(
                    "{what} `{label}.{port}` is {}; {val} is not {want}",
                    v.kind.name()
                ),
                None,
            )
        };
        let ctx = |e: Error| Error::new(format!("{what} {label}.{port}: {}", e.message), e.help);
        match v.kind {
            VarKind::Real => {
                let x = val.as_f64().ok_or_else(|| bad("a number"))?;
                inst.set_real(&[v.vr], &[x]).map_err(ctx)
            }
            VarKind::Integer | VarKind::Enumeration => {
                let x = val
                    .as_i64()
                    .or_else(|| val.as_f64().filter(|x| x.fract() == 0.0).map(|x| x as i64))
                    .or_else(|| val.as_bool().map(|b| b as i64))
                    .and_then(|x| i32::try_from(x).ok())
                    .ok_or_else(|| bad("an integer"))?;
                inst.set_integer(&[v.vr], &[x]).map_err(ctx)
            }
            VarKind::Boolean => {
                let b = val
                    .as_bool()
                    .or_else(|| val.as_f64().map(|x| x != 0.0))
                    .ok_or_else(|| bad("a boolean"))?;
                inst.set_boolean(&[v.vr], &[b as i32]).map_err(ctx)
            }
            VarKind::String => {
                let s = val.as_str().ok_or_else(|| bad("a string"))?;
                inst.set_string(v.vr, s).map_err(ctx)
            }
        }
    }

    /// Sets the start value of every variable of every instance that takes one
    /// in `phase` (see [`start`]), except those the multi-model sets.
    fn apply_starts(
        &mut self,
        phase: start::Phase,
        params: &[(usize, String, Json)],
    ) -> Result<(), Error> {
        for i in 0..self.instances.len() {
            let inst = &self.instances[i];
            let list = start::starts(&inst.md, phase).map_err(|e| {
                Error::new(
                    format!("{}: {e}", inst.label),
                    Some("fix the FMU's modelDescription.xml, or set that variable in the multi-model's \"parameters\"".to_string()),
                )
            })?;
            for (name, val) in list {
                if !params.iter().any(|(j, p, _)| *j == i && *p == name) {
                    self.set_param(i, &name, &val, "start value of")?;
                }
            }
        }
        Ok(())
    }

    /// Fails on the first NaN or infinite Real output (in column order of instances).
    fn check_finite(&self) -> Result<(), CosimError> {
        for (inst, o) in self.instances.iter().zip(&self.outputs) {
            if let Some(j) = o.real.iter().position(|x| !x.is_finite()) {
                return Err(CosimError::NonFinite {
                    instance: inst.label.clone(),
                    variable: o.real_name[j].clone(),
                    value: o.real[j],
                    time: self.t,
                    step: self.k,
                });
            }
        }
        Ok(())
    }

    fn get_outputs(&mut self) -> Result<(), Error> {
        for (inst, o) in self.instances.iter_mut().zip(self.outputs.iter_mut()) {
            inst.get_real(&o.real_vr, &mut o.real)?;
            inst.get_integer(&o.int_vr, &mut o.int)?;
            inst.get_boolean(&o.bool_vr, &mut o.boolean)?;
        }
        Ok(())
    }

    fn value(&self, s: Src) -> f64 {
        match s {
            Src::Out { inst, kind, slot } => {
                let o = &self.outputs[inst];
                match kind {
                    VarKind::Real => o.real[slot],
                    VarKind::Integer => o.int[slot] as f64,
                    _ => o.boolean[slot] as f64,
                }
            }
            Src::Attack(j) => self.attacks[j].output,
        }
    }

    fn set_inputs(&mut self) -> Result<(), Error> {
        for i in 0..self.instances.len() {
            let mut inp = std::mem::take(&mut self.inputs[i]);
            for (v, s) in inp.real.iter_mut().zip(&inp.real_src) {
                *v = self.value(*s);
            }
            for (v, s) in inp.int.iter_mut().zip(&inp.int_src) {
                *v = self.value(*s) as i32;
            }
            for (v, s) in inp.boolean.iter_mut().zip(&inp.bool_src) {
                *v = self.value(*s) as i32;
            }
            let inst = &mut self.instances[i];
            let r = inst
                .set_real(&inp.real_vr, &inp.real)
                .and_then(|_| inst.set_integer(&inp.int_vr, &inp.int))
                .and_then(|_| inst.set_boolean(&inp.bool_vr, &inp.boolean));
            self.inputs[i] = inp;
            r?;
        }
        Ok(())
    }

    fn emit(&mut self, sink: &mut dyn Sink, step: f64) -> Result<(), Error> {
        for c in 0..self.columns.len() {
            self.row[c] = self.value(self.columns[c].1);
        }
        if let Some(Ok(w)) = &mut self.watch {
            w.observe(self.k, &self.row);
        }
        sink.row(self.t, step, &self.row)
    }

    /// Initialises every instance and writes the row at the start time.
    pub fn initialize(&mut self, sink: &mut dyn Sink) -> Result<(), CosimError> {
        sink.header(&self.columns())?;
        let (start, end) = (self.coe.start, self.coe.end);
        for inst in &mut self.instances {
            inst.setup_experiment(start, Some(end))?;
        }
        let params = std::mem::take(&mut self.params);
        self.apply_starts(start::Phase::Instantiated, &params)?;
        for (i, port, val) in &params {
            self.set_param(*i, port, val, "parameter")?;
        }
        for inst in &mut self.instances {
            inst.enter_initialization_mode()?;
        }
        self.apply_starts(start::Phase::Initialization, &params)?;
        self.get_outputs()?;
        self.set_inputs()?;
        for inst in &mut self.instances {
            inst.exit_initialization_mode()?;
        }
        self.get_outputs()?;
        self.t = start;
        self.k = 0;
        self.emit(sink, 0.0)?;
        self.check_finite()
    }

    /// One step of the Jacobi master: inputs from the outputs at t, every
    /// instance and attack steps, outputs at t + h.
    pub fn step(&mut self, sink: &mut dyn Sink) -> Result<(), CosimError> {
        let h = self.coe.h;
        self.set_inputs()?;
        for j in 0..self.attacks.len() {
            let input = self.value(self.attacks[j].input);
            let a = &mut self.attacks[j];
            let active = a.automaton.tick();
            a.output = platoon_model::step::alter(&input, active.then_some(a.spec.value));
        }
        let t = self.t;
        for inst in &mut self.instances {
            inst.do_step(t, h)?;
        }
        // Maestro accumulates time.
        self.t += h;
        self.k += 1;
        self.get_outputs()?;
        self.emit(sink, h)?;
        self.check_finite()
    }

    /// Runs from start to end time; stops at the first error (rows so far are in the sink).
    pub fn run(&mut self, sink: &mut dyn Sink) -> Result<(), CosimError> {
        self.initialize(sink)?;
        for _ in 0..self.coe.steps() {
            self.step(sink)?;
        }
        for inst in &mut self.instances {
            inst.terminate()?;
        }
        Ok(())
    }

    /// Collisions, minimum gaps and spacing errors of the rows so far (as
    /// `platoon simulate` reports them), with the platoon's model; or why the
    /// multi-model's cars were not recognised. Once.
    pub fn platoon_summary(&mut self) -> Result<(Model, Summary), platoon::NotAPlatoon> {
        let w = self
            .watch
            .take()
            .unwrap_or(Err(platoon::NotAPlatoon::Taken))?;
        let model = w.model.clone();
        let s = w
            .finish()
            .map_err(|e| platoon::NotAPlatoon::Model(e.to_string()))?;
        Ok((model, s))
    }

    /// The latest row: column name and value.
    pub fn last_row(&self) -> Vec<(String, f64)> {
        self.columns
            .iter()
            .zip(&self.row)
            .map(|(c, v)| (c.0.name.clone(), *v))
            .collect()
    }
}
