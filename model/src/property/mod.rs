//! The property language: a small bounded temporal logic over the discrete
//! time of a run, with quantitative semantics on simulated traces and
//! three-valued semantics on reach tubes.
//!
//! # Grammar
//!
//! ```text
//! formula  := or ( "implies" formula )?            right-associative
//! or       := and ( "or" and )*
//! and      := unary ( "and" unary )*
//! unary    := "not" unary
//!           | ("always" | "eventually") window? unary
//!           | primary
//! window   := "[" NUMBER "," NUMBER? "]"           seconds; "[a,]" = from a to the end
//! primary  := "true" | "false" | "(" formula ")" | comparison | NAME
//! comparison := side ( "<" | "<=" | ">" | ">=" ) side     at most one side an abs
//! side     := "abs" "(" linear ")" | linear
//! linear   := product ( ("+" | "-") product )*
//! product  := factor ( ("*" | "/") factor )*        one factor of `*` must be a number,
//!                                                   the divisor of `/` a nonzero number
//! factor   := NUMBER | SIGNAL | "(" linear ")" | ("-" | "+") factor
//! SIGNAL   := UNIT "." PORT | WORD   leader.x|v|a, carN.x|v, caccN.accdes,
//!                                    <attack>.output, gap.carN, spacing.carN, headway.carN
//! NAME     := WORD                  a built-in or a named [[property]]
//! WORD     := [A-Za-z_][A-Za-z0-9_]* ( "-" [A-Za-z0-9_]+ )*   (dashes only between
//!             characters: `no-collision`, `speed-attack`; a port has none, so
//!             `car1.x-car2.x` is a difference)
//! NUMBER   := 4 | 0.5 | .5 | 1e-3 | 2.5E+2
//! ```
//!
//! # Precedence, tightest first
//! 1. comparisons (their arithmetic binds tighter than any logic);
//! 2. the prefix operators `not`, `always[a,b]`, `eventually[a,b]`: they apply
//!    to the next unary formula, so `always gap.car1 > 0 and gap.car2 > 0` is
//!    `(always gap.car1 > 0) and gap.car2 > 0` — write
//!    `always (gap.car1 > 0 and gap.car2 > 0)` to constrain both at every step;
//! 3. `and`; 4. `or`; 5. `implies` (right-associative).
//!
//! A `(` where a formula is expected opens an arithmetic group when the
//! matching `)` is followed by an arithmetic or comparison operator
//! (`(car1.x - car2.x) >= 4`), and a formula group otherwise.
//!
//! # Meaning
//! A formula holds at a step; a property is evaluated at step 0. So a bare
//! comparison speaks of step 0 only; `always φ` means φ at every step of the run.
//! `always[a,b] φ` holds at step k when φ holds at every step j with t_j - t_k
//! in [a, b]; `eventually[a,b] φ` when it holds at one. Windows are cut at the
//! end of the run: an empty window makes `always` true and `eventually` false.
//!
//! Time bounds become steps with the model's h: a is rounded up and b down,
//! each with a tolerance of 1e-9 steps against representation noise, so the
//! window holds exactly the grid times in [a, b]. With h = 0.1, [10, 20] is
//! steps 100..=200 and [10.05, 20.05] steps 101..=200. A window with no grid
//! time (`[10.01, 10.05]`), or that starts after the horizon, is an error.
//!
//! Numbers are folded at parse time (one f64 coefficient per signal and one
//! constant per side); `gap`, `spacing` and `headway` expand to output
//! differences and the model's lengths; the result is one atom
//! `Σ c_i * s_i + c0 (> | >=) 0` per comparison (`e < r` becomes `r - e > 0`),
//! two for an `abs`: `abs(e) <= r` is `e <= r and -e <= r`, `abs(e) >= r` is
//! `e >= r or -e >= r`.
//!
//! # Names
//! [`resolve`] takes a built-in name, the name of a scenario `[[property]]`
//! (or of a property file's, with [`resolve_in`]), or a formula. Inside a
//! formula a NAME refers to the same; built-ins win over scenario names, and a
//! property that refers to itself is an error.
//!
//! # Built-ins
//! See [`BUILTINS`]. `no-collision` is `always (gap.carN > 0 and ...)` (bumper
//! contact); `authors-accident` is `always (headway.carN > 0 and ...)` (the
//! authors' Accident.py, lengths ignored); `safe-distance` is the half-second
//! rule `always (gap.carN - 0.5*carN.v >= 0 and ...)`; `platoon-intact` is
//! `always[T - window, T] (abs(spacing.carN) <= tolerance and ...)` with the
//! scenario's `broken` settings (T - window is rounded up to the grid, the same
//! rule as the simulator's broken metric, `Model::broken_window_start`).
//!
//! # Semantics on a trace ([`Property::evaluate`])
//! Standard discrete-time STL robustness at step 0: an atom's value, `min`/`max`
//! for `and`/`or` and over windows, negation flips the sign, `implies a b` =
//! `or(not a, b)`; `+inf`/`-inf` for `true`/`false` and empty windows. The
//! boolean verdict is computed alongside, so `e >= 0` holds and `e > 0` fails at
//! e = 0, both with robustness 0; otherwise the sign of the robustness is the
//! verdict. A NaN atom value fails both comparisons and makes the robustness NaN.
//! The deciding step is the step whose value settles the verdict: the first
//! violating step of a violated `always`, the first satisfying step of a
//! satisfied `eventually`, the latest needed step otherwise.
//!
//! # Semantics on a tube ([`Property::three_valued`])
//! Kleene logic over per-(atom, step) enclosures; steps the tube does not reach
//! are UNKNOWN. When not TRUE, the [`Target`] is the (atom, step, direction)
//! whose bound attains the robustness lower bound: the smallest among the
//! non-TRUE operands of `and`/`always`, the largest (the bottleneck) among the
//! operands of `or`/`eventually`, all of which must be falsified. When TRUE,
//! the margin is the robustness lower bound (≥ 0).

mod ast;
mod compile;
mod eval;
mod file;
mod parse;
mod tube;

pub use ast::{fmt_num, CmpOp, Comparison, Formula, Linear, Pos, Side, Term, Window};
pub use compile::{
    builtin, compile_formula, resolve, resolve_in, resolve_states, stealthy, stealthy_question,
    Atom, Invariant, Property, StateScope, BUILTINS, STEP_TOLERANCE,
};
pub use eval::{AtomTrace, Evaluation};
pub use file::{is_property_name, parse_property_file};
pub use parse::{parse, PropertyError, MAX_DEPTH};
pub use tube::{AtomBounds, AtomTube, Direction, Target, Truth, TubeVerdict};
