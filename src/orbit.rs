//! Osculating two-body elements from an inertial state.

use crate::consts::R_EARTH_M;
use nalgebra::Vector3;

/// Osculating Keplerian elements, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Elements {
    /// Semi-major axis, m (negative for a hyperbola).
    pub semi_major_axis_m: f64,
    /// Eccentricity.
    pub eccentricity: f64,
    /// Inclination, rad.
    pub inclination_rad: f64,
    /// Perigee radius, m.
    pub perigee_radius_m: f64,
    /// Apogee radius, m (infinite when unbound).
    pub apogee_radius_m: f64,
    /// Period, s (infinite when unbound).
    pub period_s: f64,
    /// Specific orbital energy, J/kg.
    pub energy_j_kg: f64,
}

impl Elements {
    /// Elements of position `r` (m) and inertial velocity `v` (m/s) about a body of
    /// gravitational parameter `mu` (m³/s²); frame z is the body's rotation axis.
    pub fn from_state(r: &Vector3<f64>, v: &Vector3<f64>, mu: f64) -> Elements {
        let rn = r.norm();
        let h = r.cross(v);
        let hn = h.norm();
        let energy = 0.5 * v.norm_squared() - mu / rn;
        let e_vec = v.cross(&h) / mu - r / rn;
        let e = e_vec.norm();
        let a = -mu / (2.0 * energy);
        // Perigee from the angular momentum avoids the a(1 − e) cancellation near e = 1.
        let p = hn * hn / mu;
        let rp = p / (1.0 + e);
        let (ra, period) = if e < 1.0 && energy < 0.0 {
            (
                p / (1.0 - e),
                2.0 * std::f64::consts::PI * (a.powi(3) / mu).sqrt(),
            )
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        Elements {
            semi_major_axis_m: a,
            eccentricity: e,
            inclination_rad: if hn > 0.0 {
                (h.z / hn).clamp(-1.0, 1.0).acos()
            } else {
                0.0
            },
            perigee_radius_m: rp,
            apogee_radius_m: ra,
            period_s: period,
            energy_j_kg: energy,
        }
    }

    /// Perigee altitude over the equatorial radius R_E, m.
    pub fn perigee_altitude_m(&self) -> f64 {
        self.perigee_radius_m - R_EARTH_M
    }

    /// Apogee altitude over R_E, m (infinite when unbound).
    pub fn apogee_altitude_m(&self) -> f64 {
        self.apogee_radius_m - R_EARTH_M
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::consts::MU_EARTH_M3_S2;

    #[test]
    fn analytic_elliptic_orbit_from_perigee_state() {
        // Oracle (textbook two-body relations, Curtis 2014 §2–4): an orbit with perigee
        // 6678.137 km (300 km over R_E) and apogee 7378.137 km (1000 km) started at perigee has
        // a = 7028.137 km, e = 350/7028.137 = 0.049800, v_p = sqrt(μ(2/r_p − 1/a)),
        // T = 2π sqrt(a³/μ) = 2π × 933.26 = 5863.69 s.
        let (rp, ra) = (6_678_137.0, 7_378_137.0);
        let a = 0.5 * (rp + ra);
        let vp = (MU_EARTH_M3_S2 * (2.0 / rp - 1.0 / a)).sqrt();
        let inc = 28.5f64.to_radians();
        let r = Vector3::new(rp, 0.0, 0.0);
        let v = Vector3::new(0.0, vp * inc.cos(), vp * inc.sin());
        let el = Elements::from_state(&r, &v, MU_EARTH_M3_S2);
        assert!((el.semi_major_axis_m - 7_028_137.0).abs() < 1e-3);
        assert!((el.eccentricity - 350.0 / 7028.137).abs() < 1e-9);
        assert!((el.perigee_altitude_m() - 300e3).abs() < 1e-3);
        assert!((el.apogee_altitude_m() - 1000e3).abs() < 1e-3);
        assert!((el.inclination_rad - inc).abs() < 1e-12);
        assert!((el.period_s - 5863.69).abs() < 0.01, "{}", el.period_s);
    }

    #[test]
    fn analytic_circular_and_escape() {
        // Oracle: v = sqrt(μ/r) gives e = 0 and r_p = r_a = r; v = sqrt(2μ/r) is parabolic.
        let r0 = R_EARTH_M + 400e3;
        let r = Vector3::new(0.0, r0, 0.0);
        let vc = (MU_EARTH_M3_S2 / r0).sqrt();
        let el = Elements::from_state(&r, &Vector3::new(-vc, 0.0, 0.0), MU_EARTH_M3_S2);
        assert!(el.eccentricity < 1e-12);
        assert!((el.perigee_radius_m - r0).abs() < 1e-6 && (el.apogee_radius_m - r0).abs() < 1e-6);
        let el = Elements::from_state(
            &r,
            &Vector3::new(-vc * 2f64.sqrt() * 1.0001, 0.0, 0.0),
            MU_EARTH_M3_S2,
        );
        assert!(el.eccentricity > 1.0 && el.apogee_radius_m.is_infinite());
        assert!((el.perigee_radius_m - r0).abs() < 1e-3);
    }

    #[test]
    fn analytic_vertical_shot_has_zero_perigee_radius() {
        // Oracle: radial velocity only → h = 0, a degenerate ellipse with r_p = 0.
        let r = Vector3::new(R_EARTH_M + 100e3, 0.0, 0.0);
        let el = Elements::from_state(&r, &Vector3::new(1000.0, 0.0, 0.0), MU_EARTH_M3_S2);
        assert!(el.perigee_radius_m.abs() < 1e-6);
        assert!((el.eccentricity - 1.0).abs() < 1e-12);
    }
}
