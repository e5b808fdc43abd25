//! Problem, algorithm and solution kept apart, as in ReachabilityAnalysis.jl:
//! a [`Problem`] is a model whose ranges are the box and a property; an
//! [`Algorithm`] is a parameter value ([`AffineReach`], [`IntervalReach`], or
//! either as a [`Method`]); the solution is a [`Flowpipe`].

use crate::affine::Affine;
use crate::engine::{run, Flowpipe, Rounding, RunOptions, GEN_BIG_F32};
use crate::interval::Iv;
use crate::spec::Spec;
use inari::Interval;
use platoon_model::Model;
use serde::Serialize;

/// A reachability problem: a model whose ranges are the box, the property
/// whose atoms are enclosed, and the exact enclosures of the leader
/// profile's shape at every step ([`shape_table`], shared by sub-boxes).
#[derive(Clone, Copy)]
pub struct Problem<'a, S> {
    pub model: &'a Model,
    pub spec: &'a S,
    pub shapes: &'a [Interval],
}

impl<'a, S: Spec> Problem<'a, S> {
    pub fn new(model: &'a Model, spec: &'a S, shapes: &'a [Interval]) -> Self {
        Problem {
            model,
            spec,
            shapes,
        }
    }

    /// The same problem on another box (a sub-box or one start choice of the model).
    pub fn on(&self, model: &'a Model) -> Self {
        Problem { model, ..*self }
    }
}

/// A reachability algorithm: interprets the step function over one domain.
pub trait Algorithm: Sync {
    fn name(&self) -> &'static str;
    /// The flowpipe of `problem`: per-step enclosures of its atoms (and outputs).
    fn flowpipe<S: Spec>(&self, problem: &Problem<'_, S>, opts: RunOptions) -> Flowpipe;
}

/// Affine forms, with the rounding re-expression of [`SymDomain::after_step`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
#[must_use]
pub struct AffineReach {
    pub rounding: Option<Rounding>,
}

impl AffineReach {
    /// A rounding scheme suited to the model: float32 controllers round far more.
    pub fn rounding_for(m: &Model) -> Rounding {
        // Rounding symbols cost 2 N per generation: large platoons keep fewer.
        if m.cars.len() > 16 {
            return Rounding {
                window: 16,
                generations: if m.precision == platoon_model::Precision::F64 {
                    2
                } else {
                    GEN_BIG_F32
                },
            };
        }
        match m.precision {
            platoon_model::Precision::F64 => Rounding {
                window: 16,
                generations: 4,
            },
            platoon_model::Precision::F32Cacc => Rounding {
                window: 16,
                generations: 16,
            },
        }
    }

    pub fn with_rounding(self, r: Rounding) -> Self {
        AffineReach { rounding: Some(r) }
    }
}

/// Plain interval boxes: the baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
pub struct IntervalReach;

impl Algorithm for AffineReach {
    fn name(&self) -> &'static str {
        "affine"
    }
    fn flowpipe<S: Spec>(&self, problem: &Problem<'_, S>, opts: RunOptions) -> Flowpipe {
        let r = self
            .rounding
            .unwrap_or_else(|| AffineReach::rounding_for(problem.model));
        run::<Affine, S>(problem, opts, r, Method::Affine(*self))
    }
}

impl Algorithm for IntervalReach {
    fn name(&self) -> &'static str {
        "interval"
    }
    fn flowpipe<S: Spec>(&self, problem: &Problem<'_, S>, opts: RunOptions) -> Flowpipe {
        let no_rounding = Rounding {
            window: 0,
            generations: 0,
        };
        run::<Iv, S>(problem, opts, no_rounding, Method::Interval(*self))
    }
}

/// Which sound domain encloses the reachable states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum DomainKind {
    #[default]
    Affine,
    Interval,
}

impl DomainKind {
    pub fn name(self) -> &'static str {
        match self {
            DomainKind::Affine => "affine",
            DomainKind::Interval => "interval",
        }
    }
}

/// A method as a value (ReachabilityAnalysis.jl's `alg`): the domain and its
/// parameters. Verification options hold one; every flowpipe and report
/// records the one that computed it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "domain", rename_all = "kebab-case")]
pub enum Method {
    Affine(AffineReach),
    Interval(IntervalReach),
}

impl Default for Method {
    fn default() -> Self {
        Method::Affine(AffineReach::default())
    }
}

impl Method {
    /// The method of a domain, with its default parameters.
    pub fn of(kind: DomainKind) -> Method {
        match kind {
            DomainKind::Affine => Method::Affine(AffineReach::default()),
            DomainKind::Interval => Method::Interval(IntervalReach),
        }
    }

    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    pub fn kind(&self) -> DomainKind {
        match self {
            Method::Affine(_) => DomainKind::Affine,
            Method::Interval(_) => DomainKind::Interval,
        }
    }

    /// The affine parameters, where the method has them.
    pub fn affine(&self) -> Option<AffineReach> {
        match self {
            Method::Affine(a) => Some(*a),
            Method::Interval(_) => None,
        }
    }
}

impl Algorithm for Method {
    fn name(&self) -> &'static str {
        self.kind().name()
    }
    fn flowpipe<S: Spec>(&self, problem: &Problem<'_, S>, opts: RunOptions) -> Flowpipe {
        match self {
            Method::Affine(a) => a.flowpipe(problem, opts),
            Method::Interval(i) => i.flowpipe(problem, opts),
        }
    }
}
