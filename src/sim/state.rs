//! Named views of the integration states, and the two formulations' conversions between their
//! states and the formulation-free [`Snapshot`].
//!
//! The integrator works on flat `SVector`s; everything else reads and writes them through the
//! views here (`CartFree`, `CartHold`, `SphFree`, `SphHold`), so no index is spelled out
//! anywhere else. Every state carries, after the mass, the three loss integrals
//! ([`Losses`]); a held state also carries the distance travelled along the launcher.

use super::dynamics::{
    local_frame, omega_cross, CartesianFree, CartesianHold, Models, Phase, SphericalFree,
    SphericalHold,
};
use super::flight::Snapshot;
use crate::models::geodesy::Figure;
use crate::numerics::integrate::System;
use nalgebra::{SVector, Vector3};

/// Free-flight state size: position/velocity (6) or (r, δ, λ, v, φ, A), mass, three losses.
pub const NF: usize = 10;
/// Held-launch state size: position (3) or (r, δ, λ), speed, mass, three losses, distance.
pub const NH: usize = 9;

/// A free-flight state vector.
pub type FreeY = SVector<f64, NF>;
/// A held-launch state vector.
pub type HoldY = SVector<f64, NH>;

/// The ΔV loss integrals along the inertial velocity, m/s (see [`super::dynamics`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Losses {
    /// `∫ −v̂_I·g dt`.
    pub gravity_m_s: f64,
    /// `∫ (D/m) v̂_I·û_air dt`.
    pub drag_m_s: f64,
    /// Thrust off the inertial velocity, and the launcher's guiding force.
    pub steering_m_s: f64,
}

impl Losses {
    #[inline]
    fn read<const N: usize>(y: &SVector<f64, N>, i: usize) -> Losses {
        Losses {
            gravity_m_s: y[i],
            drag_m_s: y[i + 1],
            steering_m_s: y[i + 2],
        }
    }
}

/// The launcher's direction: elevation above the local horizon and azimuth from north, rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaunchAngles {
    /// Elevation φ0, rad.
    pub elevation_rad: f64,
    /// Azimuth A0, rad.
    pub azimuth_rad: f64,
}

impl LaunchAngles {
    /// The launch direction (unit, inertial components) at position `r`.
    #[inline]
    pub fn direction(&self, r: &Vector3<f64>) -> Vector3<f64> {
        let (up, east, north) = local_frame(r);
        crate::models::steering::local_direction(
            &up,
            &east,
            &north,
            self.elevation_rad,
            self.azimuth_rad,
        )
    }
}

/// Cartesian free flight: inertial position and velocity, mass, losses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartFree {
    /// Position, m.
    pub r_m: Vector3<f64>,
    /// Inertial velocity, m/s.
    pub v_m_s: Vector3<f64>,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Loss integrals, m/s.
    pub losses: Losses,
}

impl CartFree {
    /// Index of the mass.
    pub const MASS: usize = 6;
    /// Index of the first loss integral.
    pub const LOSSES: usize = 7;

    /// Reads a state (or a derivative: then each field holds its rate).
    #[inline]
    pub fn of(y: &FreeY) -> Self {
        CartFree {
            r_m: Vector3::new(y[0], y[1], y[2]),
            v_m_s: Vector3::new(y[3], y[4], y[5]),
            mass_kg: y[Self::MASS],
            losses: Losses::read(y, Self::LOSSES),
        }
    }
    /// Packs the state (or derivative).
    #[inline]
    pub fn y(&self) -> FreeY {
        let l = &self.losses;
        FreeY::from([
            self.r_m.x,
            self.r_m.y,
            self.r_m.z,
            self.v_m_s.x,
            self.v_m_s.y,
            self.v_m_s.z,
            self.mass_kg,
            l.gravity_m_s,
            l.drag_m_s,
            l.steering_m_s,
        ])
    }
}

/// Cartesian held launch: position, speed along the launcher, mass, losses, distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartHold {
    /// Position, m.
    pub r_m: Vector3<f64>,
    /// Earth-relative speed along the launch direction, m/s.
    pub speed_m_s: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Loss integrals, m/s.
    pub losses: Losses,
    /// Distance travelled along the launcher, m.
    pub distance_m: f64,
}

/// Index of the speed along the launcher in a held state (both formulations).
pub const HOLD_SPEED: usize = 3;
/// Index of the mass in a held state (both formulations).
pub const HOLD_MASS: usize = 4;
/// Index of the first loss integral in a held state (both formulations).
pub const HOLD_LOSSES: usize = 5;
/// Index of the distance along the launcher in a held state (both formulations).
pub const HOLD_DISTANCE: usize = 8;

impl CartHold {
    /// Reads a state (or derivative).
    #[inline]
    pub fn of(y: &HoldY) -> Self {
        CartHold {
            r_m: Vector3::new(y[0], y[1], y[2]),
            speed_m_s: y[HOLD_SPEED],
            mass_kg: y[HOLD_MASS],
            losses: Losses::read(y, HOLD_LOSSES),
            distance_m: y[HOLD_DISTANCE],
        }
    }
    /// Packs the state (or derivative).
    #[inline]
    pub fn y(&self) -> HoldY {
        let l = &self.losses;
        HoldY::from([
            self.r_m.x,
            self.r_m.y,
            self.r_m.z,
            self.speed_m_s,
            self.mass_kg,
            l.gravity_m_s,
            l.drag_m_s,
            l.steering_m_s,
            self.distance_m,
        ])
    }
}

/// Spherical free flight (`docs/model.md` §7): radius, latitude, Earth-fixed longitude, relative
/// speed, flight-path angle, azimuth, mass, losses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphFree {
    /// Radius, m.
    pub radius_m: f64,
    /// Geocentric latitude δ, rad.
    pub latitude_rad: f64,
    /// Earth-fixed longitude λ, rad.
    pub longitude_rad: f64,
    /// Earth-relative speed, m/s.
    pub speed_m_s: f64,
    /// Relative flight-path angle φ, rad.
    pub fpa_rad: f64,
    /// Relative azimuth A, rad.
    pub azimuth_rad: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Loss integrals, m/s.
    pub losses: Losses,
}

impl SphFree {
    /// Reads a state (or derivative).
    #[inline]
    pub fn of(y: &FreeY) -> Self {
        SphFree {
            radius_m: y[0],
            latitude_rad: y[1],
            longitude_rad: y[2],
            speed_m_s: y[3],
            fpa_rad: y[4],
            azimuth_rad: y[5],
            mass_kg: y[CartFree::MASS],
            losses: Losses::read(y, CartFree::LOSSES),
        }
    }
    /// Packs the state (or derivative).
    #[inline]
    pub fn y(&self) -> FreeY {
        let l = &self.losses;
        FreeY::from([
            self.radius_m,
            self.latitude_rad,
            self.longitude_rad,
            self.speed_m_s,
            self.fpa_rad,
            self.azimuth_rad,
            self.mass_kg,
            l.gravity_m_s,
            l.drag_m_s,
            l.steering_m_s,
        ])
    }
}

/// Spherical held launch: radius, latitude, longitude, speed, mass, losses, distance (φ and A
/// fixed at the launch angles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphHold {
    /// Radius, m.
    pub radius_m: f64,
    /// Geocentric latitude δ, rad.
    pub latitude_rad: f64,
    /// Earth-fixed longitude λ, rad.
    pub longitude_rad: f64,
    /// Earth-relative speed along the launcher, m/s.
    pub speed_m_s: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Loss integrals, m/s.
    pub losses: Losses,
    /// Distance travelled along the launcher, m.
    pub distance_m: f64,
}

impl SphHold {
    /// Reads a state (or derivative).
    #[inline]
    pub fn of(y: &HoldY) -> Self {
        SphHold {
            radius_m: y[0],
            latitude_rad: y[1],
            longitude_rad: y[2],
            speed_m_s: y[HOLD_SPEED],
            mass_kg: y[HOLD_MASS],
            losses: Losses::read(y, HOLD_LOSSES),
            distance_m: y[HOLD_DISTANCE],
        }
    }
    /// Packs the state (or derivative).
    #[inline]
    pub fn y(&self) -> HoldY {
        let l = &self.losses;
        HoldY::from([
            self.radius_m,
            self.latitude_rad,
            self.longitude_rad,
            self.speed_m_s,
            self.mass_kg,
            l.gravity_m_s,
            l.drag_m_s,
            l.steering_m_s,
            self.distance_m,
        ])
    }
}

/// Flight-path angle of `v` above the local horizontal at `r`, rad; NaN at rest (undefined).
pub fn fpa(r: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    let vn = v.norm();
    if vn > 0.0 {
        (r.dot(v) / (r.norm() * vn)).clamp(-1.0, 1.0).asin()
    } else {
        f64::NAN
    }
}

/// What one formulation provides to the flight driver: its two systems and the conversions
/// between its states and snapshots.
pub(crate) trait Form {
    type Free<'a>: System<NF>;
    type Hold<'a>: System<NH>;
    fn free<'a>(m: &'a Models, ph: Phase<'a>) -> Self::Free<'a>;
    fn hold<'a>(m: &'a Models, ph: Phase<'a>) -> Self::Hold<'a>;
    fn snap_free(w: f64, fig: Figure, t: f64, y: &FreeY) -> Snapshot;
    fn snap_hold(w: f64, fig: Figure, t: f64, y: &HoldY, launch: &LaunchAngles) -> Snapshot;
    /// Radial distance of a free state (for the impact event, cheap), m.
    fn radius_free(y: &FreeY) -> f64;
    /// Radial distance of a held state, m.
    fn radius_hold(y: &HoldY) -> f64;
    fn hold_to_free(w: f64, t: f64, y: &HoldY, launch: &LaunchAngles) -> FreeY;
    fn initial_hold(r0: &Vector3<f64>, mass: f64) -> HoldY;
    fn initial_free(w: f64, r0: &Vector3<f64>, v_rel: &Vector3<f64>, mass: f64) -> FreeY;
    /// Mass of a free state, kg.
    fn mass_free(y: &FreeY) -> f64 {
        y[CartFree::MASS]
    }
    /// Sets the mass of a free state.
    fn set_mass_free(y: &mut FreeY, m: f64) {
        y[CartFree::MASS] = m;
    }
    /// Speed along the launcher of a held state, m/s.
    fn hold_speed(y: &HoldY) -> f64 {
        y[HOLD_SPEED]
    }
    /// Distance along the launcher of a held state, m.
    fn hold_distance(y: &HoldY) -> f64 {
        y[HOLD_DISTANCE]
    }
    /// Sets the mass of a held state.
    fn set_mass_hold(y: &mut HoldY, m: f64) {
        y[HOLD_MASS] = m;
    }
}

/// The Cartesian formulation.
pub(crate) struct Cart;

impl Form for Cart {
    type Free<'a> = CartesianFree<'a>;
    type Hold<'a> = CartesianHold<'a>;
    fn free<'a>(models: &'a Models, phase: Phase<'a>) -> CartesianFree<'a> {
        CartesianFree { models, phase }
    }
    fn hold<'a>(models: &'a Models, phase: Phase<'a>) -> CartesianHold<'a> {
        CartesianHold::new(models, phase)
    }
    fn snap_free(w: f64, fig: Figure, t: f64, y: &FreeY) -> Snapshot {
        let s = CartFree::of(y);
        Snapshot {
            t,
            r: s.r_m,
            v_inertial: s.v_m_s,
            v_relative: s.v_m_s - omega_cross(w, &s.r_m),
            mass_kg: s.mass_kg,
            losses: s.losses,
            earth_angle_rad: w * t,
            figure: fig,
        }
    }
    fn snap_hold(w: f64, fig: Figure, t: f64, y: &HoldY, launch: &LaunchAngles) -> Snapshot {
        let s = CartHold::of(y);
        let vr = launch.direction(&s.r_m) * s.speed_m_s;
        Snapshot {
            t,
            r: s.r_m,
            v_inertial: vr + omega_cross(w, &s.r_m),
            v_relative: vr,
            mass_kg: s.mass_kg,
            losses: s.losses,
            earth_angle_rad: w * t,
            figure: fig,
        }
    }
    fn radius_free(y: &FreeY) -> f64 {
        (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt()
    }
    fn radius_hold(y: &HoldY) -> f64 {
        (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt()
    }
    fn hold_to_free(w: f64, t: f64, y: &HoldY, launch: &LaunchAngles) -> FreeY {
        let s = Self::snap_hold(w, Figure::Sphere, t, y, launch);
        let mut f = CartFree::of(&Self::initial_free(w, &s.r, &s.v_relative, s.mass_kg));
        f.losses = s.losses;
        f.y()
    }
    fn initial_hold(r0: &Vector3<f64>, mass: f64) -> HoldY {
        CartHold {
            r_m: *r0,
            speed_m_s: 0.0,
            mass_kg: mass,
            losses: Losses::default(),
            distance_m: 0.0,
        }
        .y()
    }
    fn initial_free(w: f64, r0: &Vector3<f64>, v_rel: &Vector3<f64>, mass: f64) -> FreeY {
        CartFree {
            r_m: *r0,
            v_m_s: v_rel + omega_cross(w, r0),
            mass_kg: mass,
            losses: Losses::default(),
        }
        .y()
    }
}

/// The spherical formulation.
pub(crate) struct Sph;

impl Sph {
    /// Inertial position of (r, δ, Earth-fixed λ) at time t.
    fn position(w: f64, t: f64, r: f64, dl: f64, lon: f64) -> Vector3<f64> {
        let lam = lon + w * t;
        Vector3::new(dl.cos() * lam.cos(), dl.cos() * lam.sin(), dl.sin()) * r
    }
    fn rel_velocity(r: &Vector3<f64>, v: f64, phi: f64, az: f64) -> Vector3<f64> {
        let (up, east, north) = local_frame(r);
        (up * phi.sin() + east * (phi.cos() * az.sin()) + north * (phi.cos() * az.cos())) * v
    }
}

impl Form for Sph {
    type Free<'a> = SphericalFree<'a>;
    type Hold<'a> = SphericalHold<'a>;
    fn free<'a>(models: &'a Models, phase: Phase<'a>) -> SphericalFree<'a> {
        SphericalFree { models, phase }
    }
    fn hold<'a>(models: &'a Models, phase: Phase<'a>) -> SphericalHold<'a> {
        SphericalHold::new(models, phase)
    }
    fn snap_free(w: f64, fig: Figure, t: f64, y: &FreeY) -> Snapshot {
        let s = SphFree::of(y);
        let r = Self::position(w, t, s.radius_m, s.latitude_rad, s.longitude_rad);
        let vr = Self::rel_velocity(&r, s.speed_m_s, s.fpa_rad, s.azimuth_rad);
        Snapshot {
            t,
            r,
            v_inertial: vr + omega_cross(w, &r),
            v_relative: vr,
            mass_kg: s.mass_kg,
            losses: s.losses,
            earth_angle_rad: w * t,
            figure: fig,
        }
    }
    fn snap_hold(w: f64, fig: Figure, t: f64, y: &HoldY, launch: &LaunchAngles) -> Snapshot {
        let s = SphHold::of(y);
        let r = Self::position(w, t, s.radius_m, s.latitude_rad, s.longitude_rad);
        let vr = Self::rel_velocity(&r, s.speed_m_s, launch.elevation_rad, launch.azimuth_rad);
        Snapshot {
            t,
            r,
            v_inertial: vr + omega_cross(w, &r),
            v_relative: vr,
            mass_kg: s.mass_kg,
            losses: s.losses,
            earth_angle_rad: w * t,
            figure: fig,
        }
    }
    fn radius_free(y: &FreeY) -> f64 {
        y[0]
    }
    fn radius_hold(y: &HoldY) -> f64 {
        y[0]
    }
    fn hold_to_free(_w: f64, _t: f64, y: &HoldY, launch: &LaunchAngles) -> FreeY {
        let h = SphHold::of(y);
        SphFree {
            radius_m: h.radius_m,
            latitude_rad: h.latitude_rad,
            longitude_rad: h.longitude_rad,
            speed_m_s: h.speed_m_s,
            fpa_rad: launch.elevation_rad,
            azimuth_rad: launch.azimuth_rad,
            mass_kg: h.mass_kg,
            losses: h.losses,
        }
        .y()
    }
    fn initial_hold(r0: &Vector3<f64>, mass: f64) -> HoldY {
        let radius_m = r0.norm();
        SphHold {
            radius_m,
            latitude_rad: (r0.z / radius_m).asin(),
            longitude_rad: r0.y.atan2(r0.x),
            speed_m_s: 0.0,
            mass_kg: mass,
            losses: Losses::default(),
            distance_m: 0.0,
        }
        .y()
    }
    fn initial_free(_w: f64, r0: &Vector3<f64>, v_rel: &Vector3<f64>, mass: f64) -> FreeY {
        let radius_m = r0.norm();
        let (_, east, north) = local_frame(r0);
        SphFree {
            radius_m,
            latitude_rad: (r0.z / radius_m).asin(),
            longitude_rad: r0.y.atan2(r0.x),
            speed_m_s: v_rel.norm(),
            fpa_rad: fpa(r0, v_rel),
            azimuth_rad: v_rel.dot(&east).atan2(v_rel.dot(&north)),
            mass_kg: mass,
            losses: Losses::default(),
        }
        .y()
    }
}
