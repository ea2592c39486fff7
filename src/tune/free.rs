//! `vsb tune --free`: solve any numeric mission-file key (or a group of keys that take one
//! value) for a [`Rule`] at last burnout, instead of the last stage's ignition delay.
//!
//! Every trial value is applied to the mission's TOML text through
//! [`Mission::parse_with_values`], so the mission flown is exactly the file with that value
//! written in, parsed and validated as a file is. A trial value the file's rules refuse (an
//! elevation above 90°, a pitch outside ±90°, ...) is a *wall* of the search, like a flight
//! that ends before last burnout; the starting value must be accepted (else its error is the
//! answer, exit 2). The 1-D methods are those of the ignition-delay search (module
//! [`crate::tune`]): outward bracketing with doubling steps, then Brent–Dekker for a root,
//! Brent's minimisation for an extremum, and a target beside the extremum (perigee beside its
//! maximum, apogee beside its minimum).
//!
//! **Two free keys** (a nested 1-D in 1-D search, like `--also-elevation`): the second key is
//! solved for an *inner* rule at every trial value of the first, warm-started from the
//! previous solution, and the first key is solved for the main rule on the resulting
//! flights. A first-key value at which the inner rule has no solution is infeasible. Example:
//! the launch elevation for perigee = 187 km while the held pitch keeps the inertial
//! flight-path angle at last burnout 0.

use std::cell::{Cell, RefCell};
use std::path::Path;

use super::{
    apogee_km_of_neg_inv, fly_to_burnout, fpa_rad, impact_inside, neg_inv_apogee, neg_inv_radius,
    perigee_m, within, Rule, Seen,
};
use crate::consts::R_EARTH_M;
use crate::error::{Error, Result, TuneError};
use crate::mission::overrides::Override;
use crate::mission::Mission;
use crate::numerics::bracket::{
    bracket_sign_change, feasible_start, solve_bracket, solve_min, solve_target, Axis, Extremum,
    Memo, Target,
};
use crate::orbit::Elements;
use crate::sim::{Flight, Formulation};

/// Default first step of the outward search, in the key's own unit (1° for an angle).
pub const FREE_STEP: f64 = 1.0;
/// Root tolerance, in the key's unit.
pub const FREE_XTOL: f64 = 1e-8;
/// Minimisation tolerance, in the key's unit (an extremum is flat).
pub const FREE_MIN_XTOL: f64 = 1e-5;
/// How close to a wall (a refused value or a flight ending early) a search goes, in the key's
/// unit.
pub const FREE_EDGE_TOL: f64 = 1e-6;
/// Half-width of the search range when none is given, in the key's unit (the file's own
/// rules are the walls).
pub const FREE_DEFAULT_HALF_RANGE: f64 = 1e4;

/// One free variable: mission keys that all take its value, and its search range.
#[derive(Clone, Debug, PartialEq)]
pub struct Free {
    /// Dotted mission keys ([`crate::mission::overrides`] syntax, indices 0-based), e.g.
    /// `launch.elevation_deg` or both held pitches `stage[1].steering.pitch_deg` and
    /// `stage[2].steering.pitch_deg`.
    pub keys: Vec<String>,
    /// Search range `(lo, hi)` in the key's unit; `None`: the starting value ±
    /// [`FREE_DEFAULT_HALF_RANGE`], bounded by the file's rules.
    pub range: Option<(f64, f64)>,
}

impl Free {
    /// Parses `KEY[,KEY...][=LO..HI]`, e.g. `launch.elevation_deg=60..90` or
    /// `stage[1].steering.pitch_deg,stage[2].steering.pitch_deg`.
    pub fn parse(s: &str) -> Result<Free> {
        let bad = |why: &str| {
            Error::Invalid(format!(
                "--free: expected KEY[,KEY...][=LO..HI] with KEY a mission key such as \
                 launch.elevation_deg or stage[1].steering.pitch_deg and LO < HI numbers \
                 ({why}; got {s:?})"
            ))
        };
        let (keys, range) = match s.split_once('=') {
            Some((k, r)) => {
                let (lo, hi) = r
                    .split_once("..")
                    .ok_or_else(|| bad("the range must be LO..HI"))?;
                let num = |t: &str| t.trim().parse::<f64>().ok().filter(|x| x.is_finite());
                match (num(lo), num(hi)) {
                    (Some(lo), Some(hi)) if lo < hi => (k, Some((lo, hi))),
                    _ => return Err(bad("LO and HI must be finite numbers with LO < HI")),
                }
            }
            None => (s, None),
        };
        let keys: Vec<String> = keys.split(',').map(|k| k.trim().to_string()).collect();
        if keys.iter().any(String::is_empty) {
            return Err(bad("empty key"));
        }
        Ok(Free { keys, range })
    }

    /// The keys as written to `--free` (comma-joined).
    pub fn name(&self) -> String {
        self.keys.join(",")
    }

    /// The `--free` argument that reproduces this variable.
    pub fn arg(&self) -> String {
        match self.range {
            Some((lo, hi)) => format!("{}={lo}..{hi}", self.name()),
            None => self.name(),
        }
    }

    fn overrides(&self, x: f64) -> Vec<Override> {
        self.keys.iter().map(|k| Override::set(k, x)).collect()
    }
}

/// One solved free variable.
#[derive(Clone, Debug)]
pub struct FreeValue {
    /// The variable's keys and range.
    pub free: Free,
    /// The solved value, in the key's unit.
    pub value: f64,
    /// The mission file's value of its first key (`None` if the file does not set it).
    pub nominal: Option<f64>,
}

/// A solution of [`solve_free`].
#[derive(Clone, Debug)]
pub struct FreeTuned {
    /// The rule the first free variable solves.
    pub rule: Rule,
    /// The rule the second free variable solves (two free variables only).
    pub inner_rule: Option<Rule>,
    /// The solved variables, in the order given.
    pub values: Vec<FreeValue>,
    /// Relative flight-path angle at last burnout, degrees.
    pub flight_path_angle_deg: f64,
    /// Inertial flight-path angle at last burnout, degrees.
    pub flight_path_angle_inertial_deg: f64,
    /// Osculating elements at last burnout.
    pub elements: Elements,
    /// The flight to last burnout at the solution.
    pub flight: Flight,
    /// The mission at the solution (the file with the solved values written in).
    pub mission: Mission,
    /// Flights evaluated by the whole search.
    pub evaluations: usize,
    /// Trial values the mission file's rules refused (walls of the search).
    pub refused: usize,
}

/// The numeric value of the dotted `key` in mission text `doc` (`None` if absent or not a
/// number).
fn value_in(doc: &toml_edit::DocumentMut, key: &str) -> Option<f64> {
    let mut doc = doc.clone();
    let v = value_mut(&mut doc, key)?;
    v.as_float().or_else(|| v.as_integer().map(|n| n as f64))
}

/// Solves `free` (one or two variables) so that last burnout meets `rule` (with two, the second
/// variable meets `inner_rule` at every trial of the first). `text` is the mission file's text,
/// `path` its name in messages.
///
/// Errors: [`Error::Input`] when the starting values are refused by the mission's rules (or a
/// key does not exist); [`Error::Invalid`] for bad options; [`Error::Tune`] when no solution
/// exists; [`Error::Flight`] for a broken flight.
pub fn solve_free(
    text: &str,
    path: Option<&Path>,
    free: &[Free],
    rule: &Rule,
    inner_rule: Option<&Rule>,
    formulation: Formulation,
) -> Result<FreeTuned> {
    rule.validate()?;
    if let Some(r) = inner_rule {
        r.validate()?;
    }
    match (free.len(), inner_rule) {
        (1, None) | (2, Some(_)) => {}
        (1, Some(_)) => {
            return Err(Error::Invalid(
                "tune: an inner target needs a second free variable (--free given once)".into(),
            ))
        }
        (2, None) => {
            return Err(Error::Invalid(
                "tune: two free variables need an inner target for the second one \
                 (--inner-target)"
                    .into(),
            ))
        }
        (n, _) => {
            return Err(Error::Invalid(format!(
                "tune: one or two free variables can be solved (got {n})"
            )))
        }
    }
    let doc: toml_edit::DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
        Error::Invalid(format!(
            "the mission text does not parse as TOML: {}",
            e.to_string().trim_end()
        ))
    })?;
    let mut starts = Vec::new();
    let mut axes = Vec::new();
    for f in free {
        let nominal = value_in(&doc, &f.keys[0]);
        let start = match (nominal, f.range) {
            (Some(x), Some((lo, hi))) if (lo..=hi).contains(&x) => x,
            (Some(_), Some((lo, hi))) | (None, Some((lo, hi))) => 0.5 * (lo + hi),
            (Some(x), None) => x,
            (None, None) => {
                return Err(Error::Invalid(format!(
                    "--free {}: the mission file does not set {} to a number, so give a \
                     range (KEY=LO..HI) to start from its middle",
                    f.name(),
                    f.keys[0]
                )))
            }
        };
        let (lo, hi) = f.range.unwrap_or((
            start - FREE_DEFAULT_HALF_RANGE,
            start + FREE_DEFAULT_HALF_RANGE,
        ));
        starts.push((start, nominal));
        axes.push(Axis {
            lo,
            hi,
            step: FREE_STEP.min(0.125 * (hi - lo)),
            edge_tol: FREE_EDGE_TOL,
            root_xtol: FREE_XTOL,
            min_xtol: FREE_MIN_XTOL,
        });
    }
    // The starting point must be a valid mission: its error is the user's to fix.
    let start_overrides: Vec<Override> = free
        .iter()
        .zip(&starts)
        .flat_map(|(f, (x, _))| f.overrides(*x))
        .collect();
    Mission::parse_with_values(text, path, &start_overrides)?;

    let cx = FreeCtx {
        text,
        path,
        formulation,
        count: Cell::new(0),
        refused: Cell::new(0),
    };
    let (values, flight) = if let (Some(inner), [outer_f, inner_f]) = (inner_rule, free) {
        let memo: Memo<(f64, Flight)> = Memo::new();
        let warm = Cell::new(starts[1].0);
        let solve_inner = |x: f64| {
            memo.get(x, |x| {
                let fly = |y: f64| {
                    let mut o = outer_f.overrides(x);
                    o.extend(inner_f.overrides(y));
                    cx.fly(&o)
                };
                match cx.solve_1d(&fly, inner, warm.get(), &axes[1], &inner_f.name()) {
                    Ok((y, f)) => {
                        warm.set(y);
                        Ok(Some((y, f)))
                    }
                    // No inner solution at this outer value: infeasible.
                    Err(Error::Tune(_)) => Ok(None),
                    Err(e) => Err(e),
                }
            })
        };
        let fly_outer = |x: f64| Ok(solve_inner(x)?.map(|(_, f)| f));
        let label = format!(
            "{} (with {} solving {})",
            outer_f.name(),
            inner_f.name(),
            inner.describe()
        );
        let (x, _) = cx.solve_1d(&fly_outer, rule, starts[0].0, &axes[0], &label)?;
        let (y, f) = solve_inner(x)?.ok_or_else(|| {
            Error::from(TuneError::Unreachable(format!(
                "{}: the inner solve fails at the solved {} = {x}",
                label,
                outer_f.name()
            )))
        })?;
        (vec![x, y], f)
    } else {
        let f0 = &free[0];
        let fly = |x: f64| cx.fly(&f0.overrides(x));
        let (x, f) = cx.solve_1d(&fly, rule, starts[0].0, &axes[0], &f0.name())?;
        (vec![x], f)
    };
    let all: Vec<Override> = free
        .iter()
        .zip(&values)
        .flat_map(|(f, x)| f.overrides(*x))
        .collect();
    let (mission, _) = Mission::parse_with_values(text, path, &all)?;
    Ok(FreeTuned {
        rule: *rule,
        inner_rule: inner_rule.copied(),
        values: free
            .iter()
            .zip(&values)
            .zip(&starts)
            .map(|((f, x), (_, nominal))| FreeValue {
                free: f.clone(),
                value: *x,
                nominal: *nominal,
            })
            .collect(),
        flight_path_angle_deg: flight.burnout.flight_path_angle_rad().to_degrees(),
        flight_path_angle_inertial_deg: flight
            .burnout
            .flight_path_angle_inertial_rad()
            .to_degrees(),
        elements: flight.elements,
        flight,
        mission,
        evaluations: cx.count.get(),
        refused: cx.refused.get(),
    })
}

/// The mission text `original` with the solved values of `tuned` written in (every key of
/// each variable), comments and layout kept: each value's trailing comment gains
/// `SOLVED by <command>` (replacing an earlier such note). Values in full precision, so the
/// file flies to the same solution.
pub fn free_mission_text(original: &str, tuned: &FreeTuned, command: &str) -> Result<String> {
    let all: Vec<Override> = tuned
        .values
        .iter()
        .flat_map(|v| v.free.overrides(v.value))
        .collect();
    let edited =
        crate::mission::overrides::edit_text(original, &all).map_err(|(_, e)| Error::Invalid(e))?;
    let mut doc: toml_edit::DocumentMut = edited
        .parse()
        .map_err(|e: toml_edit::TomlError| Error::Invalid(e.to_string()))?;
    for v in &tuned.values {
        for key in &v.free.keys {
            let value = value_mut(&mut doc, key)
                .ok_or_else(|| Error::Invalid(format!("{key}: not a value in the mission text")))?;
            let old = value
                .decor()
                .suffix()
                .and_then(|s| s.as_str())
                .unwrap_or("")
                .to_string();
            let kept = match old.find(" SOLVED by ") {
                Some(i) => old[..i].trim_end().trim_end_matches(';').to_string(),
                None => old.trim_end().to_string(),
            };
            let note = format!("SOLVED by {command}");
            let suffix = if kept.contains('#') {
                format!("{kept}; {note}")
            } else {
                format!("  # {note}")
            };
            value.decor_mut().set_suffix(suffix);
        }
    }
    Ok(doc.to_string())
}

/// The value at dotted `key` (a segment may index an array of tables or of values), mutable.
fn value_mut<'d>(
    doc: &'d mut toml_edit::DocumentMut,
    key: &str,
) -> Option<&'d mut toml_edit::Value> {
    use toml_edit::{Item, Value};
    let segs: Vec<(&str, Option<usize>)> = key
        .split('.')
        .map(|seg| match seg.split_once('[') {
            Some((n, rest)) => Some((n, Some(rest.strip_suffix(']')?.trim().parse().ok()?))),
            None => Some((seg, None)),
        })
        .collect::<Option<_>>()?;
    let (&(last, last_index), path) = segs.split_last()?;
    let mut table: &mut dyn toml_edit::TableLike = doc.as_table_mut();
    for &(name, index) in path {
        let item = table.get_mut(name)?;
        table = match (item, index) {
            (Item::Table(t), None) => t,
            (Item::Value(Value::InlineTable(t)), None) => t,
            (Item::ArrayOfTables(a), Some(i)) => a.get_mut(i)?,
            (Item::Value(Value::Array(a)), Some(i)) => a.get_mut(i)?.as_inline_table_mut()?,
            _ => return None,
        };
    }
    let v = table.get_mut(last)?.as_value_mut()?;
    match last_index {
        None => Some(v),
        Some(i) => v.as_array_mut()?.get_mut(i),
    }
}

/// The search's shared context.
struct FreeCtx<'t> {
    text: &'t str,
    path: Option<&'t Path>,
    formulation: Formulation,
    count: Cell<usize>,
    refused: Cell<usize>,
}

impl FreeCtx<'_> {
    /// The mission with `o` applied, flown to last burnout; `None` when the value is refused
    /// by the file's rules or the flight ends first.
    fn fly(&self, o: &[Override]) -> Result<Option<Flight>> {
        let Ok((m, _)) = Mission::parse_with_values(self.text, self.path, o) else {
            self.refused.set(self.refused.get() + 1);
            return Ok(None);
        };
        self.count.set(self.count.get() + 1);
        fly_to_burnout(m, self.formulation)
    }

    fn no_solution(&self, label: &str, what: String) -> Error {
        TuneError::Unreachable(format!("no {label} {what}")).into()
    }

    /// Solves one variable for `rule`, starting at `start`: (value, flight at it).
    fn solve_1d(
        &self,
        fly: &dyn Fn(f64) -> Result<Option<Flight>>,
        rule: &Rule,
        start: f64,
        axis: &Axis,
        label: &str,
    ) -> Result<(f64, Flight)> {
        let memo: Memo<Flight> = Memo::new();
        let seen = RefCell::new(Seen::new());
        let flight_at = |x: f64| memo.get(x, fly);
        let measure = |x: f64, m: &dyn Fn(&Flight) -> f64| -> Result<Option<f64>> {
            let v = flight_at(x)?.map(|f| m(&f));
            seen.borrow_mut().note(x, v);
            Ok(v)
        };
        let range = format!("in [{}, {}]", axis.lo, axis.hi);
        let tried = |s: &Seen, unit: &dyn Fn(f64) -> String| {
            format!(
                "over the values tried, {:.6}–{:.6}, it stays between {} and {}{}",
                s.x.0,
                s.x.1,
                unit(s.v.0),
                unit(s.v.1),
                if s.infeasible > 0 {
                    format!(
                        " ({} values tried were refused by the mission's rules or ended before \
                         last burnout)",
                        s.infeasible
                    )
                } else {
                    String::new()
                }
            )
        };
        let km = |v: f64| format!("{:.3} km", v / 1e3);
        let solved = match *rule {
            Rule::FlightPathAngle | Rule::FlightPathAngleInertial => {
                let inertial = matches!(rule, Rule::FlightPathAngleInertial);
                let mut g = |x: f64| measure(x, &|f: &Flight| fpa_rad(f, inertial));
                let Some((x0, g0, walls)) = feasible_start(&mut g, start, axis)? else {
                    return Err(self.no_solution(label, format!("{range} reaches last burnout")));
                };
                let Some(br) = bracket_sign_change(&mut g, (x0, g0), axis, &[1.0, -1.0], walls)?
                else {
                    let s = *seen.borrow();
                    return Err(self.no_solution(
                        label,
                        format!(
                            "gives a flight-path angle of 0 at last burnout: {}",
                            tried(&s, &|v| format!("{:.4}°", v.to_degrees()))
                        ),
                    ));
                };
                let x = solve_bracket(&mut g, br, axis.root_xtol, &impact_inside)?;
                let res = g(x)?.unwrap_or(f64::NAN);
                if !within(res, 1e-6) {
                    return Err(self.no_solution(
                        label,
                        format!(
                            "gives a flight-path angle of 0: it jumps across 0 at {x} \
                             (residual {:.3e}°)",
                            res.to_degrees()
                        ),
                    ));
                }
                x
            }
            Rule::MaxPerigee => {
                let mut f = |x: f64| measure(x, &|f: &Flight| -perigee_m(f));
                solve_min(&mut f, start, axis)?.ok_or_else(|| {
                    self.no_solution(label, format!("{range} reaches last burnout"))
                })?
            }
            Rule::PerigeeAltitude(h) => {
                let mut q = |x: f64| measure(x, &perigee_m);
                match solve_target(
                    &mut q,
                    h,
                    Extremum::Max,
                    (start, start),
                    axis,
                    &impact_inside,
                )? {
                    Target::Solved(x) => {
                        let res = q(x)?.unwrap_or(f64::NAN) - h;
                        if !within(res, 1.0) {
                            return Err(self.no_solution(
                                label,
                                format!(
                                    "gives a perigee of {}: it jumps across it at {x} \
                                     (residual {res:.3} m)",
                                    km(h)
                                ),
                            ));
                        }
                        x
                    }
                    Target::Unreachable(x, q) => {
                        return Err(self.no_solution(
                            label,
                            format!(
                                "gives an osculating perigee of {} at last burnout: the \
                                 highest reachable is {}, at {x:.6}",
                                km(h),
                                km(q)
                            ),
                        ))
                    }
                    Target::NotFound | Target::Infeasible => {
                        let s = *seen.borrow();
                        return Err(self.no_solution(
                            label,
                            format!(
                                "gives an osculating perigee of {} at last burnout: {}",
                                km(h),
                                tried(&s, &km)
                            ),
                        ));
                    }
                }
            }
            Rule::ApogeeAltitude(h) => {
                // The apogee is low on the suborbital branches too: its minimum is searched
                // from the perigee's maximum (the insertion), as for the ignition delay.
                let mut neg_hp = |x: f64| measure(x, &|f: &Flight| -perigee_m(f));
                let from = solve_min(&mut neg_hp, start, axis)?.unwrap_or(start);
                *seen.borrow_mut() = Seen::new();
                let mut q = |x: f64| measure(x, &neg_inv_apogee);
                let qt = neg_inv_radius(h);
                match solve_target(
                    &mut q,
                    qt,
                    Extremum::Min,
                    (from, start),
                    axis,
                    &impact_inside,
                )? {
                    Target::Solved(x) => {
                        let res = q(x)?.unwrap_or(f64::NAN) - qt;
                        if !within(res, 1.0 / (R_EARTH_M + h).powi(2)) {
                            return Err(self.no_solution(
                                label,
                                format!("gives an apogee of {}: it jumps across it at {x}", km(h)),
                            ));
                        }
                        x
                    }
                    Target::Unreachable(x, q) => {
                        return Err(self.no_solution(
                            label,
                            format!(
                                "gives an osculating apogee of {} at last burnout: the lowest \
                                 reachable is {}, at {x:.6}",
                                km(h),
                                apogee_km_of_neg_inv(q)
                            ),
                        ))
                    }
                    Target::NotFound | Target::Infeasible => {
                        let s = *seen.borrow();
                        return Err(self.no_solution(
                            label,
                            format!(
                                "gives an osculating apogee of {} at last burnout: {}",
                                km(h),
                                tried(&s, &|v| apogee_km_of_neg_inv(v))
                            ),
                        ));
                    }
                }
            }
        };
        let flight = flight_at(solved)?.ok_or_else(|| {
            self.no_solution(
                label,
                format!("was found: the solution {solved} does not reach last burnout"),
            )
        })?;
        Ok((solved, flight))
    }
}
