//! Equations of motion: a 3-DOF point mass over the rotating Earth, drag along the velocity
//! relative to the air (no lift), thrust along the air-relative velocity (gravity turn) or along
//! a steering command, in two formulations that share every force model:
//!
//! * **Cartesian** (primary, singularity-free): position and velocity in an Earth-centred
//!   inertial frame whose x axis is the Earth-fixed x axis at t = 0, z along the rotation axis.
//! * **Spherical** (the thesis's eqs 4.61–4.83 as corrected in `docs/model.md` §7): radius,
//!   geocentric latitude, Earth-fixed longitude, relative speed, flight-path angle, azimuth.
//!
//! Each has a *free* system (N = 10) and a *held* system (N = 9) for the launch phase, in which
//! the relative velocity stays along the launch direction in the local horizontal frame
//! (`docs/model.md` §8); the launcher's guiding force is then the constraint force.
//!
//! Every state carries, after the mass, three loss integrals along the inertial velocity:
//! gravity `∫ −v̂_I·g dt`, drag `∫ (D/m) v̂_I·û_air dt` and steering
//! `∫ [T/m (1 − v̂_I·û_T) − v̂_I·N/m] dt` (û_air the air-relative velocity's direction, û_T the
//! thrust direction, N the launcher's constraint force), so that
//! `|v_I(t)| = |v_I(0)| + Σ v_e ln(m0/mf) − gravity − drag − steering` holds exactly.
//!
//! The wind ([`crate::models::wind`]) moves the air: `v_air = v_rel − w`. Steering commands and
//! wind are flown by the Cartesian systems only; the spherical ones are the thesis's gravity
//! turn in still air (the driver refuses anything else for them).

use super::state::{
    CartFree, CartHold, FreeY, HoldY, LaunchAngles, Losses, SphFree, SphHold, NF, NH,
};
use crate::models::aero::{flow, Drag, Flow};
use crate::models::atmosphere::{AtmState, AtmosphereModel};
use crate::models::geodesy::Figure;
use crate::models::gravity::Gravity;
use crate::models::propulsion::{ambient_thrust_n, Engine};
use crate::models::steering::Command;
use crate::models::wind::Wind;
use crate::numerics::integrate::System;
use nalgebra::Vector3;

/// The models a flight uses, built once.
#[derive(Debug, Clone)]
pub struct Models {
    /// Atmosphere.
    pub atmosphere: AtmosphereModel,
    /// Gravity.
    pub gravity: Gravity,
    /// Drag.
    pub drag: Drag,
    /// Earth rotation rate, rad/s (`consts::OMEGA_EARTH_RAD_S`, or 0 for a non-rotating Earth).
    pub omega_rad_s: f64,
    /// Wind.
    pub wind: Wind,
    /// The figure altitudes are measured over (sphere or WGS-84).
    pub figure: Figure,
}

/// The discrete configuration of one integration arc.
#[derive(Clone, Copy)]
pub struct Phase<'a> {
    /// The engine burning and its ignition time, s.
    pub burning: Option<(&'a Engine, f64)>,
    /// The burning stage's nozzle exit area, m² (0: thrust independent of ambient pressure).
    pub exit_area_m2: f64,
    /// Drag reference area, m².
    pub area_m2: f64,
    /// Knudsen characteristic length, m.
    pub length_m: f64,
    /// Which side of the transonic band's Cd jump the arc is on.
    pub transonic: bool,
    /// A constant Cd replacing the model (the separated payload's, if set).
    pub cd_fixed: Option<f64>,
    /// Launch direction (used by held systems).
    pub launch: LaunchAngles,
    /// Whether the launcher holds the vehicle (thrust along it, whatever `steer` says).
    pub held: bool,
    /// A gravity turn in still air (`steer` along the air and no wind): the equations take
    /// their short path.
    pub plain: bool,
    /// Thrust direction in free flight.
    pub steer: Command<'a>,
}

/// Forces at one instant.
#[derive(Clone, Copy, Debug)]
pub struct Loads {
    /// Air state.
    pub atm: AtmState,
    /// Flow state.
    pub flow: Flow,
    /// Drag coefficient.
    pub cd: f64,
    /// Thrust, N (at the ambient pressure, with a nozzle exit area).
    pub thrust_n: f64,
    /// Vacuum thrust minus thrust, p_a A_e while burning, N (booked with the drag loss: both
    /// are what the atmosphere takes).
    pub back_pressure_n: f64,
    /// Drag, N.
    pub drag_n: f64,
    /// Propellant flow, kg/s.
    pub mass_flow_kg_s: f64,
}

impl Loads {
    /// The drag-loss rate `drag_rate` plus the nozzle's back-pressure loss p_a A_e / m (mass
    /// `m`), which only a stage with a nozzle exit area has: without one the rate is returned
    /// untouched (the thesis's arithmetic, bit for bit, at the cost of one comparison).
    #[inline]
    fn with_back_pressure(&self, drag_rate: f64, m: f64) -> f64 {
        if self.back_pressure_n > 0.0 {
            drag_rate + self.back_pressure_n / m
        } else {
            drag_rate
        }
    }
}

impl Models {
    /// Thrust, drag and mass flow at time `t`, altitude `alt_m`, relative speed `v_m_s`.
    #[inline(always)]
    pub fn loads(&self, ph: &Phase<'_>, t: f64, alt_m: f64, v_m_s: f64) -> Loads {
        // Lanes (an experiment): one switch to the next lane per right-hand side; compiled
        // out without the feature.
        #[cfg(feature = "lanes")]
        crate::mc::lanes::switch();
        let atm = self.atmosphere.at(alt_m);
        let fl = flow(&atm, v_m_s, ph.length_m);
        let cd = match ph.cd_fixed {
            Some(c) => c,
            None => self.drag.cd(&fl, ph.transonic),
        };
        let (thrust_n, mass_flow_kg_s, back_pressure_n) = match ph.burning {
            Some((e, t_ign)) => {
                let f_vac = e.thrust_n(t - t_ign);
                // `Engine::mass_flow_kg_s` without evaluating the thrust law a second time.
                let mdot = f_vac / e.exhaust_velocity_m_s();
                if ph.exit_area_m2 > 0.0 {
                    let f = ambient_thrust_n(f_vac, atm.pressure_pa, ph.exit_area_m2);
                    (f, mdot, f_vac - f)
                } else {
                    (f_vac, mdot, 0.0)
                }
            }
            None => (0.0, 0.0, 0.0),
        };
        Loads {
            atm,
            flow: fl,
            cd,
            thrust_n,
            back_pressure_n,
            drag_n: fl.dynamic_pressure_pa * ph.area_m2 * cd,
            mass_flow_kg_s,
        }
    }
}

impl Models {
    /// The wind's velocity at position `r` (radius `rn`), inertial components, m/s.
    #[inline]
    pub fn wind_at(&self, r: &Vector3<f64>, rn: f64) -> Vector3<f64> {
        let (e, n) = self.wind.east_north_m_s(self.figure.altitude_m(rn, r.z));
        let (_, east, north) = local_frame(r);
        east * e + north * n
    }

    /// The air-relative velocity at `r` of a vehicle moving at `v_rel` relative to the Earth.
    #[inline]
    pub fn air_velocity(&self, r: &Vector3<f64>, v_rel: &Vector3<f64>) -> Vector3<f64> {
        if self.wind.is_calm() {
            *v_rel
        } else {
            v_rel - self.wind_at(r, r.norm())
        }
    }
}

impl Losses {
    /// The loss rates of a vehicle whose thrust and drag both act along the air-relative
    /// velocity û (a gravity turn), given the inertial velocity's direction `vi`, gravity `g`,
    /// the loads, the mass and `cos_iu = v̂_I·û`.
    #[inline]
    fn thrust_along_air(
        vi: &Vector3<f64>,
        g: &Vector3<f64>,
        l: &Loads,
        m: f64,
        cos_iu: f64,
    ) -> Losses {
        Losses {
            gravity_m_s: -vi.dot(g),
            drag_m_s: l.with_back_pressure(l.drag_n / m * cos_iu, m),
            steering_m_s: l.thrust_n / m * (1.0 - cos_iu),
        }
    }
}

/// `v / |v|`, or `fallback` where `v` is zero.
#[inline]
fn unit_or(v: &Vector3<f64>, fallback: &Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > 0.0 {
        v / n
    } else {
        *fallback
    }
}

/// Unit vectors of the local horizontal frame (up, east, north) at an inertial position.
#[inline]
pub fn local_frame(r: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let rn = r.norm();
    let up = r / rn;
    let rho = (up.x * up.x + up.y * up.y).sqrt();
    // At the poles east is undefined; any horizontal direction will do for a measure-zero set.
    let east = if rho > 1e-12 {
        Vector3::new(-up.y / rho, up.x / rho, 0.0)
    } else {
        Vector3::new(0.0, 1.0, 0.0)
    };
    let north = up.cross(&east);
    (up, east, north)
}

/// ω × r for the Earth's rotation at `w` rad/s about +z.
#[inline]
pub fn omega_cross(w: f64, r: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-w * r.y, w * r.x, 0.0)
}

/// Sines and cosines of a flight-path (or launch elevation) angle φ and an azimuth A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trig {
    /// sin φ.
    pub sp: f64,
    /// cos φ.
    pub cp: f64,
    /// sin A.
    pub sa: f64,
    /// cos A.
    pub ca: f64,
}

impl Trig {
    /// The sines and cosines of `phi` and `az` (rad).
    #[inline]
    pub fn of(phi: f64, az: f64) -> Trig {
        let (sp, cp) = phi.sin_cos();
        let (sa, ca) = az.sin_cos();
        Trig { sp, cp, sa, ca }
    }

    /// The launch direction's: fixed for a whole held arc, so computed once per arc rather
    /// than per right-hand-side evaluation.
    #[inline]
    pub fn of_launch(l: &LaunchAngles) -> Trig {
        Trig::of(l.elevation_rad, l.azimuth_rad)
    }
}

/// The numerators of the spherical φ̇ and Ȧ equations (`docs/model.md` §7): `v φ̇` and
/// `v cos φ Ȧ`, from the forces and apparent accelerations perpendicular to the velocity.
/// Shared by the free spherical equations and the launcher's constraint force.
#[inline]
#[allow(clippy::too_many_arguments)]
fn turn_rate_numerators(
    w: f64,
    r: f64,
    sd: f64,
    cdl: f64,
    v: f64,
    trig: &Trig,
    g_c: f64,
    g_d: f64,
) -> (f64, f64) {
    let Trig { sp, cp, sa, ca } = *trig;
    let v_phidot = (v * v / r) * cp - g_c * cp - g_d * sp * ca
        + 2.0 * w * v * sa * cdl
        + w * w * r * cdl * (cp * cdl + sp * ca * sd);
    let v_cos_adot = (v * v / r) * cp * cp * sa * sd / cdl - g_d * sa + w * w * r * sa * sd * cdl
        - 2.0 * w * v * (sp * ca * cdl - cp * sd);
    (v_phidot, v_cos_adot)
}

/// Constraint (launcher) acceleration components that keep φ and A fixed: the free-flight
/// `v φ̇` and `v cos φ Ȧ` with the sign reversed, along e_φ = ∂û/∂φ and e_A = (∂û/∂A)/cos φ.
#[inline]
#[allow(clippy::too_many_arguments)]
fn hold_constraint(
    w: f64,
    r: f64,
    sd: f64,
    cdl: f64,
    v: f64,
    trig: &Trig,
    g_c: f64,
    g_d: f64,
) -> (f64, f64) {
    let (a, b) = turn_rate_numerators(w, r, sd, cdl, v, trig, g_c, g_d);
    (-a, -b)
}

/// The launcher carries the vehicle: at rest on it (v ≤ 0) the speed along it cannot
/// decrease, so a thrust curve that starts below the weight waits on the pad until it exceeds it.
#[inline]
fn pad_reaction(v: f64, vdot: f64) -> f64 {
    if v <= 0.0 && vdot < 0.0 {
        0.0
    } else {
        vdot
    }
}

/// Cartesian free flight.
pub struct CartesianFree<'a> {
    /// Models.
    pub models: &'a Models,
    /// Phase.
    pub phase: Phase<'a>,
}

impl CartesianFree<'_> {
    /// The thesis's case, a gravity turn in still air: thrust and drag both along the
    /// Earth-relative velocity. The same arithmetic as the general path with w = 0 and
    /// û_T = û_air, kept separate so that the common case pays for neither.
    #[inline]
    fn derivs_gravity_turn(&self, t: f64, y: &FreeY) -> FreeY {
        let CartFree {
            r_m: r,
            v_m_s: v,
            mass_kg: m,
            ..
        } = CartFree::of(y);
        let rn = r.norm();
        let v_rel = v - omega_cross(self.models.omega_rad_s, &r);
        let vr = v_rel.norm();
        let l = self
            .models
            .loads(&self.phase, t, self.models.figure.altitude_m(rn, r.z), vr);
        let u = if vr > 0.0 { v_rel / vr } else { v / v.norm() };
        let g = self.models.gravity.acceleration(&r);
        let a = u * ((l.thrust_n - l.drag_n) / m) + g;
        let vi = v / v.norm();
        let cos_iu = vi.dot(&u);
        CartFree {
            r_m: v,
            v_m_s: a,
            mass_kg: -l.mass_flow_kg_s,
            losses: Losses::thrust_along_air(&vi, &g, &l, m, cos_iu),
        }
        .y()
    }
}

impl System<NF> for CartesianFree<'_> {
    #[inline]
    fn derivs(&self, t: f64, y: &FreeY) -> FreeY {
        if self.phase.plain {
            return self.derivs_gravity_turn(t, y);
        }
        let CartFree {
            r_m: r,
            v_m_s: v,
            mass_kg: m,
            ..
        } = CartFree::of(y);
        let rn = r.norm();
        let v_rel = v - omega_cross(self.models.omega_rad_s, &r);
        let v_air = v_rel - self.models.wind_at(&r, rn);
        let va = v_air.norm();
        let l = self
            .models
            .loads(&self.phase, t, self.models.figure.altitude_m(rn, r.z), va);
        let u = if va > 0.0 { v_air / va } else { v / v.norm() };
        let g = self.models.gravity.acceleration(&r);
        let vi = v / v.norm();
        let ut = self.phase.steer.direction(t, &r, &u);
        CartFree {
            r_m: v,
            v_m_s: ut * (l.thrust_n / m) - u * (l.drag_n / m) + g,
            mass_kg: -l.mass_flow_kg_s,
            losses: Losses {
                gravity_m_s: -vi.dot(&g),
                drag_m_s: l.with_back_pressure(l.drag_n / m * vi.dot(&u), m),
                steering_m_s: l.thrust_n / m * (1.0 - vi.dot(&ut)),
            },
        }
        .y()
    }
}

/// Cartesian held launch: y = [r (3), v, m, losses (3), s].
pub struct CartesianHold<'a> {
    /// Models.
    pub models: &'a Models,
    /// Phase.
    pub phase: Phase<'a>,
    /// The launch direction's sines and cosines (`phase.launch`).
    trig: Trig,
}

impl<'a> CartesianHold<'a> {
    /// The held system of `phase` (its launch angles' sines and cosines computed once here).
    pub fn new(models: &'a Models, phase: Phase<'a>) -> Self {
        let trig = Trig::of_launch(&phase.launch);
        CartesianHold {
            models,
            phase,
            trig,
        }
    }
}

impl System<NH> for CartesianHold<'_> {
    #[inline]
    fn derivs(&self, t: f64, y: &HoldY) -> HoldY {
        let CartHold {
            r_m: r,
            speed_m_s: v,
            mass_kg: m,
            ..
        } = CartHold::of(y);
        let rn = r.norm();
        let (up, east, north) = local_frame(&r);
        let trig = self.trig;
        let Trig { sp, cp, sa, ca } = trig;
        let u = up * sp + east * (cp * sa) + north * (cp * ca);
        let sd = up.z;
        let cdl = (1.0 - sd * sd).sqrt();
        let lg = self.models.gravity.local(rn, sd, cdl);
        let g = up * (-lg.g_c) + north * lg.g_delta;
        let w = self.models.omega_rad_s;
        let wxr = omega_cross(w, &r);
        // ω × (ω × r) = −ω² (x, y, 0).
        let w2 = w * w;
        let wwr = Vector3::new(-w2 * r.x, -w2 * r.y, 0.0);
        let v_i = u * v + wxr;
        // At rest on a non-rotating Earth the inertial velocity is zero: its direction is
        // then taken as the launcher's, where it is about to point.
        let vi = unit_or(&v_i, &u);
        let (n_phi, n_az) = hold_constraint(w, rn, sd, cdl, v, &trig, lg.g_c, lg.g_delta);
        let e_phi = up * cp - east * (sp * sa) - north * (sp * ca);
        let e_az = east * ca - north * sa;
        let mut n_acc = e_phi * n_phi + e_az * n_az;
        let cos_iu = vi.dot(&u);
        let alt = self.models.figure.altitude_m(rn, r.z);
        let (l, drag_along, drag_loss) = if self.models.wind.is_calm() {
            let l = self.models.loads(&self.phase, t, alt, v.abs());
            (l, l.drag_n, l.drag_n / m * cos_iu)
        } else {
            // Drag acts along the air-relative velocity; the launcher takes the part of it
            // across the rail.
            let (e, n) = self.models.wind.east_north_m_s(alt);
            let v_air = u * v - (east * e + north * n);
            let l = self.models.loads(&self.phase, t, alt, v_air.norm());
            let ua = unit_or(&v_air, &u);
            let along = ua.dot(&u);
            n_acc += (ua - u * along) * (l.drag_n / m);
            (l, l.drag_n * along, l.drag_n / m * vi.dot(&ua))
        };
        let raw = (l.thrust_n - drag_along) / m + u.dot(&g) - u.dot(&wwr);
        let vdot = pad_reaction(v, raw);
        // The pad's reaction, while it carries the vehicle, is a guiding force too.
        if vdot - raw > 0.0 {
            n_acc += u * (vdot - raw);
        }
        CartHold {
            r_m: v_i,
            speed_m_s: vdot,
            mass_kg: -l.mass_flow_kg_s,
            losses: Losses {
                gravity_m_s: -vi.dot(&g),
                drag_m_s: l.with_back_pressure(drag_loss, m),
                steering_m_s: l.thrust_n / m * (1.0 - cos_iu) - vi.dot(&n_acc),
            },
            distance_m: v,
        }
        .y()
    }
}

/// Inertial velocity (up, east, north components) and thrust direction of a spherical state.
#[inline]
fn spherical_dirs(w: f64, r: f64, cdl: f64, v: f64, trig: &Trig) -> (Vector3<f64>, Vector3<f64>) {
    let Trig { sp, cp, sa, ca } = *trig;
    let u = Vector3::new(sp, cp * sa, cp * ca);
    let vi = u * v + Vector3::new(0.0, w * r * cdl, 0.0);
    (u, vi)
}

/// Spherical free flight (`docs/model.md` §7): y = [r, δ, λ, v, φ, A, m, losses (3)].
pub struct SphericalFree<'a> {
    /// Models.
    pub models: &'a Models,
    /// Phase.
    pub phase: Phase<'a>,
}

impl System<NF> for SphericalFree<'_> {
    #[inline]
    fn derivs(&self, t: f64, y: &FreeY) -> FreeY {
        let SphFree {
            radius_m: r,
            latitude_rad: dl,
            speed_m_s: v,
            fpa_rad: phi,
            azimuth_rad: az,
            mass_kg: m,
            ..
        } = SphFree::of(y);
        let w = self.models.omega_rad_s;
        let (sd, cdl) = dl.sin_cos();
        let trig = Trig::of(phi, az);
        let Trig { sp, cp, sa, ca } = trig;
        let l = self
            .models
            .loads(&self.phase, t, self.models.figure.altitude_m(r, r * sd), v);
        let lg = self.models.gravity.local(r, sd, cdl);
        let (g_c, g_d) = (lg.g_c, lg.g_delta);
        let (v_phidot, v_cos_adot) = turn_rate_numerators(w, r, sd, cdl, v, &trig, g_c, g_d);
        let (u, vi) = spherical_dirs(w, r, cdl, v, &trig);
        let vi = vi / vi.norm();
        let g = Vector3::new(-g_c, 0.0, g_d);
        let cos_iu = vi.dot(&u);
        SphFree {
            radius_m: v * sp,
            latitude_rad: v * cp * ca / r,
            longitude_rad: v * cp * sa / (r * cdl),
            speed_m_s: (l.thrust_n - l.drag_n) / m - g_c * sp
                + g_d * cp * ca
                + w * w * r * cdl * (sp * cdl - cp * ca * sd),
            fpa_rad: v_phidot / v,
            azimuth_rad: v_cos_adot / (v * cp),
            mass_kg: -l.mass_flow_kg_s,
            losses: Losses::thrust_along_air(&vi, &g, &l, m, cos_iu),
        }
        .y()
    }
}

/// Spherical held launch: y = [r, δ, λ, v, m, losses (3), s], φ and A fixed.
pub struct SphericalHold<'a> {
    /// Models.
    pub models: &'a Models,
    /// Phase.
    pub phase: Phase<'a>,
    /// The launch direction's sines and cosines (`phase.launch`).
    trig: Trig,
}

impl<'a> SphericalHold<'a> {
    /// The held system of `phase` (its launch angles' sines and cosines computed once here).
    pub fn new(models: &'a Models, phase: Phase<'a>) -> Self {
        let trig = Trig::of_launch(&phase.launch);
        SphericalHold {
            models,
            phase,
            trig,
        }
    }
}

impl System<NH> for SphericalHold<'_> {
    #[inline]
    fn derivs(&self, t: f64, y: &HoldY) -> HoldY {
        let SphHold {
            radius_m: r,
            latitude_rad: dl,
            speed_m_s: v,
            mass_kg: m,
            ..
        } = SphHold::of(y);
        let trig = self.trig;
        let Trig { sp, cp, sa, ca } = trig;
        let w = self.models.omega_rad_s;
        let (sd, cdl) = dl.sin_cos();
        let l = self.models.loads(
            &self.phase,
            t,
            self.models.figure.altitude_m(r, r * sd),
            v.abs(),
        );
        let lg = self.models.gravity.local(r, sd, cdl);
        let (g_c, g_d) = (lg.g_c, lg.g_delta);
        let (u, vi) = spherical_dirs(w, r, cdl, v, &trig);
        // At rest on a non-rotating Earth: the launcher's direction (see CartesianHold).
        let vi = unit_or(&vi, &u);
        let g = Vector3::new(-g_c, 0.0, g_d);
        let (n_phi, n_az) = hold_constraint(w, r, sd, cdl, v, &trig, g_c, g_d);
        let e_phi = Vector3::new(cp, -sp * sa, -sp * ca);
        let e_az = Vector3::new(0.0, ca, -sa);
        let mut n_acc = e_phi * n_phi + e_az * n_az;
        let cos_iu = vi.dot(&u);
        let raw = (l.thrust_n - l.drag_n) / m - g_c * sp
            + g_d * cp * ca
            + w * w * r * cdl * (sp * cdl - cp * ca * sd);
        let vdot = pad_reaction(v, raw);
        // The pad's reaction, while it carries the vehicle, is a guiding force too.
        if vdot - raw > 0.0 {
            n_acc += u * (vdot - raw);
        }
        SphHold {
            radius_m: v * sp,
            latitude_rad: v * cp * ca / r,
            longitude_rad: v * cp * sa / (r * cdl),
            speed_m_s: vdot,
            mass_kg: -l.mass_flow_kg_s,
            losses: Losses {
                gravity_m_s: -vi.dot(&g),
                drag_m_s: l.with_back_pressure(l.drag_n / m * cos_iu, m),
                steering_m_s: l.thrust_n / m * (1.0 - cos_iu) - vi.dot(&n_acc),
            },
            distance_m: v,
        }
        .y()
    }
}
