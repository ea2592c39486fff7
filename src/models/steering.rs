//! Steering: the direction of the thrust axis (the vehicle's attitude; a point mass has no
//! other), one programme per stage, in force while that stage is the lowest one attached
//! (from lift-off or the previous stage's separation to its own separation).
//!
//! Laws:
//!
//! * **gravity turn** (the default, the thesis's): thrust along the air-relative velocity;
//! * **attitude table**: pitch above the local horizon and azimuth (clockwise from north) against
//!   time from lift-off or from the stage's ignition, interpolated linearly (a pair of rows is a
//!   constant-rate segment); before the first row and after the last the end values hold;
//! * **inertial hold**: from a sequence event on, a fixed inertial direction, given as pitch and
//!   azimuth in the local frame at that event, or as the air-relative velocity's direction then
//!   (how spin-stabilised upper stages fly after a coast manoeuvre: SS-520, Vanguard); before the
//!   event the stage flies a gravity turn;
//! * **pitch kick**: a gravity turn, except that for `duration_s` from `start_s` after the stage's
//!   ignition the pitch falls linearly by `angle` from the air-relative velocity's pitch at the
//!   kick's start, at a fixed azimuth.
//!
//! While the launcher holds the vehicle (hold or rail departure) the thrust stays along it,
//! whatever the programme. Drag always acts along the air-relative velocity: the model is a point
//! mass with no lift, so an angle of attack changes where the thrust points, not the drag.
//!
//! The local frame the angles are measured in is the figure's: on the sphere (the thesis's) the
//! geocentric horizontal, normal to the position vector; on `figure = "wgs84"` the geodetic
//! horizontal, normal to the ellipsoid's normal at the point's geodetic latitude (the frame a
//! range's attitude programme and the launch elevation and azimuth are written in), see
//! [`Frame`].
//!
//! Dispersions act on a whole programme: a pitch bias (added to every table pitch, to a held
//! attitude's pitch, or to the kick angle), an azimuth bias (added to every azimuth) and a time
//! shift (of the table's times or the kick's start).

use crate::models::geodesy::{wgs84_geodetic, Figure};
use crate::vehicle::SequenceEvent;
use nalgebra::Vector3;

/// What the times of an attitude table count from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeFrom {
    /// Lift-off (t = 0).
    Liftoff,
    /// The ignition of the stage that owns the programme.
    Ignition,
}

/// The attitude an inertial hold keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeldAttitude {
    /// Pitch above the local horizon and azimuth from north, at the event's position, rad.
    Angles {
        /// Pitch, rad in [−π/2, π/2].
        pitch_rad: f64,
        /// Azimuth, rad.
        azimuth_rad: f64,
    },
    /// The direction of the air-relative velocity at the event.
    AirVelocity,
}

/// A steering law as the mission file states it (SI units).
#[derive(Debug, Clone, PartialEq)]
pub enum Law {
    /// Thrust along the air-relative velocity.
    GravityTurn,
    /// Pitch and azimuth against time, linearly interpolated.
    Table {
        /// Time origin of `time_s`.
        time_from: TimeFrom,
        /// Times, s, strictly increasing.
        time_s: Vec<f64>,
        /// Pitch above the local horizon, rad in [−π/2, π/2].
        pitch_rad: Vec<f64>,
        /// Azimuth from north toward east, rad.
        azimuth_rad: Vec<f64>,
    },
    /// A fixed inertial direction from `from` on.
    InertialHold {
        /// The event that starts the hold (and at which its attitude is taken).
        from: SequenceEvent,
        /// Which attitude.
        attitude: HeldAttitude,
    },
    /// A gravity turn with a linear pitch-down of `angle_rad` over `duration_s`.
    PitchKick {
        /// Start, s after the stage's ignition.
        start_s: f64,
        /// Duration, s (> 0).
        duration_s: f64,
        /// Pitch-down, rad.
        angle_rad: f64,
        /// Azimuth of the kick; `None`: the launch azimuth.
        azimuth_rad: Option<f64>,
    },
}

/// A stage's steering programme: its law and the dispersion offsets applied to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Programme {
    /// The law.
    pub law: Law,
    /// Added to every pitch (table, held angles, captured velocity) or to the kick angle, rad.
    pub pitch_bias_rad: f64,
    /// Added to every azimuth, rad.
    pub azimuth_bias_rad: f64,
    /// Added to the table's times or the kick's start, s.
    pub time_shift_s: f64,
}

impl Default for Programme {
    fn default() -> Self {
        Programme::new(Law::GravityTurn)
    }
}

impl Programme {
    /// A programme with no dispersion.
    pub fn new(law: Law) -> Self {
        Programme {
            law,
            pitch_bias_rad: 0.0,
            azimuth_bias_rad: 0.0,
            time_shift_s: 0.0,
        }
    }

    /// One line for `vsb check`: the law and its parameters in degrees and seconds.
    pub fn describe(&self) -> String {
        let d = |x: f64| x.to_degrees();
        match &self.law {
            Law::GravityTurn => "gravity turn".into(),
            Law::Table {
                time_from,
                time_s,
                pitch_rad,
                ..
            } => format!(
                "attitude table, {} rows from t = {} s to {} s after {}, pitch {:.2}° to {:.2}°",
                time_s.len(),
                time_s[0],
                time_s[time_s.len() - 1],
                match time_from {
                    TimeFrom::Liftoff => "lift-off",
                    TimeFrom::Ignition => "ignition",
                },
                d(pitch_rad[0]),
                d(pitch_rad[pitch_rad.len() - 1])
            ),
            Law::InertialHold { from, attitude } => format!(
                "inertial hold from {} ({})",
                crate::sim::EventKind::of_sequence(*from),
                match attitude {
                    HeldAttitude::Angles {
                        pitch_rad,
                        azimuth_rad,
                    } => format!("pitch {:.3}°, azimuth {:.3}°", d(*pitch_rad), d(*azimuth_rad)),
                    HeldAttitude::AirVelocity => "the air-relative velocity's direction then".into(),
                }
            ),
            Law::PitchKick {
                start_s,
                duration_s,
                angle_rad,
                azimuth_rad,
            } => format!(
                "pitch kick of {:.3}° from {start_s} s after ignition for {duration_s} s, azimuth {}",
                d(*angle_rad),
                azimuth_rad.map_or("of the launch".to_string(), |a| format!("{:.3}°", d(a)))
            ),
        }
    }

    /// True for the default gravity turn.
    pub fn is_gravity_turn(&self) -> bool {
        matches!(self.law, Law::GravityTurn)
    }

    /// Times (from lift-off) at which this programme's command has a corner or a jump, given
    /// the owning stage's ignition time: table rows, kick start and end. The flight restarts
    /// its integration there so that no step straddles one.
    pub fn breakpoints_s(&self, ignition_s: f64) -> Vec<f64> {
        match &self.law {
            Law::Table {
                time_from, time_s, ..
            } => {
                let t0 = match time_from {
                    TimeFrom::Liftoff => 0.0,
                    TimeFrom::Ignition => ignition_s,
                } + self.time_shift_s;
                time_s.iter().map(|t| t0 + t).collect()
            }
            Law::PitchKick {
                start_s,
                duration_s,
                ..
            } => {
                let t0 = ignition_s + start_s + self.time_shift_s;
                vec![t0, t0 + duration_s]
            }
            Law::GravityTurn | Law::InertialHold { .. } => Vec::new(),
        }
    }
}

/// Pitch and azimuth of a table at time `tau` (in the table's time origin), rad: linear
/// interpolation, end values held outside.
pub fn table_angles(time_s: &[f64], pitch: &[f64], azimuth: &[f64], tau: f64) -> (f64, f64) {
    let last = time_s.len() - 1;
    if tau.is_nan() || tau <= time_s[0] {
        return (pitch[0], azimuth[0]);
    }
    if tau >= time_s[last] {
        return (pitch[last], azimuth[last]);
    }
    let i = time_s.partition_point(|&x| x <= tau) - 1;
    let f = (tau - time_s[i]) / (time_s[i + 1] - time_s[i]);
    (
        pitch[i] + f * (pitch[i + 1] - pitch[i]),
        azimuth[i] + f * (azimuth[i + 1] - azimuth[i]),
    )
}

/// The local horizontal frame steering angles are measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// Up along the position vector (the sphere's vertical, the thesis's convention).
    Geocentric,
    /// Up along the WGS-84 ellipsoid's normal at the point's geodetic latitude.
    Geodetic,
}

impl Frame {
    /// The frame a figure's steering angles are written in: geocentric on the sphere,
    /// geodetic on the ellipsoid.
    pub fn of(figure: Figure) -> Frame {
        match figure {
            Figure::Sphere => Frame::Geocentric,
            Figure::Wgs84 => Frame::Geodetic,
        }
    }

    /// The unit vectors (up, east, north) of this frame at position `r` (m, Earth-centred).
    #[inline]
    pub fn axes(self, r: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        match self {
            Frame::Geocentric => crate::sim::dynamics::local_frame(r),
            Frame::Geodetic => geodetic_frame(r),
        }
    }
}

/// The geodetic local frame (up, east, north) at the Earth-centred position `r` (m): up the
/// WGS-84 ellipsoid's outward normal (cos φ cos λ, cos φ sin λ, sin φ) at the point's geodetic
/// latitude φ (NIMA TR8350.2 eq 4-14's normal; φ from [`wgs84_geodetic`]), east
/// (−sin λ, cos λ, 0) as in the geocentric frame, north = up × east. On the axis east is
/// undefined and (0, 1, 0) is taken, as [`crate::sim::dynamics::local_frame`] does. Kept out of
/// line: only missions on the ellipsoid pay for it.
#[inline(never)]
pub fn geodetic_frame(r: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (s, c, _) = wgs84_geodetic(r.norm(), r.z);
    let rho = (r.x * r.x + r.y * r.y).sqrt();
    let (cl, sl) = if rho > 1e-12 * r.norm() {
        (r.x / rho, r.y / rho)
    } else {
        (1.0, 0.0)
    };
    let up = Vector3::new(c * cl, c * sl, s);
    let east = Vector3::new(-sl, cl, 0.0);
    let north = Vector3::new(-s * cl, -s * sl, c);
    (up, east, north)
}

/// The unit vector of pitch `p` and azimuth `a` in the local frame (up, east, north).
#[inline]
pub fn local_direction(
    up: &Vector3<f64>,
    east: &Vector3<f64>,
    north: &Vector3<f64>,
    p: f64,
    a: f64,
) -> Vector3<f64> {
    let (sp, cp) = p.sin_cos();
    let (sa, ca) = a.sin_cos();
    up * sp + east * (cp * sa) + north * (cp * ca)
}

/// The thrust-direction command of one integration arc: what the equations of motion evaluate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command<'a> {
    /// Along the air-relative velocity.
    AlongAir,
    /// A fixed inertial unit vector.
    Inertial(Vector3<f64>),
    /// Local-frame angles from a table at `t − t0`, plus biases.
    Table {
        /// Table times, s.
        time_s: &'a [f64],
        /// Table pitches, rad.
        pitch_rad: &'a [f64],
        /// Table azimuths, rad.
        azimuth_rad: &'a [f64],
        /// Time origin (lift-off time of the table's zero), s.
        t0_s: f64,
        /// Pitch bias, rad.
        pitch_bias_rad: f64,
        /// Azimuth bias, rad.
        azimuth_bias_rad: f64,
        /// The local frame the angles are measured in.
        frame: Frame,
    },
    /// Local-frame pitch falling linearly from `pitch0_rad` at `t0_s` by `angle_rad` over
    /// `duration_s`, at a fixed azimuth.
    Kick {
        /// Start, s since lift-off.
        t0_s: f64,
        /// Duration, s.
        duration_s: f64,
        /// Pitch at the start, rad.
        pitch0_rad: f64,
        /// Pitch-down over the kick, rad.
        angle_rad: f64,
        /// Azimuth, rad.
        azimuth_rad: f64,
        /// The local frame the angles are measured in.
        frame: Frame,
    },
}

impl Command<'_> {
    /// True when the thrust follows the air-relative velocity.
    #[inline]
    pub fn is_along_air(&self) -> bool {
        matches!(self, Command::AlongAir)
    }

    /// The commanded thrust direction (inertial unit vector) at time `t` and position `r`;
    /// `along_air` is the air-relative velocity's unit vector (used by [`Command::AlongAir`]).
    #[inline]
    pub fn direction(&self, t: f64, r: &Vector3<f64>, along_air: &Vector3<f64>) -> Vector3<f64> {
        match *self {
            Command::AlongAir => *along_air,
            Command::Inertial(u) => u,
            Command::Table {
                time_s,
                pitch_rad,
                azimuth_rad,
                t0_s,
                pitch_bias_rad,
                azimuth_bias_rad,
                frame,
            } => {
                let (p, a) = table_angles(time_s, pitch_rad, azimuth_rad, t - t0_s);
                let (up, east, north) = frame.axes(r);
                local_direction(&up, &east, &north, p + pitch_bias_rad, a + azimuth_bias_rad)
            }
            Command::Kick {
                t0_s,
                duration_s,
                pitch0_rad,
                angle_rad,
                azimuth_rad,
                frame,
            } => {
                let f = ((t - t0_s) / duration_s).clamp(0.0, 1.0);
                let (up, east, north) = frame.axes(r);
                local_direction(&up, &east, &north, pitch0_rad - angle_rad * f, azimuth_rad)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Linear interpolation between rows, end values held, NaN gives the first row.
    #[test]
    fn table_interpolation() {
        let t = [0.0, 10.0, 20.0];
        let p = [1.0, 0.5, 0.0];
        let a = [0.0, 0.2, 0.2];
        assert_eq!(table_angles(&t, &p, &a, -5.0), (1.0, 0.0));
        let (pp, aa) = table_angles(&t, &p, &a, 5.0);
        assert!((pp - 0.75).abs() < 1e-15 && (aa - 0.1).abs() < 1e-15);
        assert_eq!(table_angles(&t, &p, &a, 25.0), (0.0, 0.2));
        assert_eq!(table_angles(&t, &p, &a, f64::NAN), (1.0, 0.0));
    }

    /// Pitch 90° is up; pitch 0, azimuth 90° is east.
    #[test]
    fn local_angles() {
        let (up, east, north) = (Vector3::x(), Vector3::y(), Vector3::z());
        let u = local_direction(&up, &east, &north, std::f64::consts::FRAC_PI_2, 0.3);
        assert!((u - up).norm() < 1e-15);
        let u = local_direction(&up, &east, &north, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((u - east).norm() < 1e-15);
    }

    /// On the ellipsoid a table's angles are measured from the geodetic horizontal.
    /// Oracle: the closed-form ellipsoid normal (cos φ cos λ, cos φ sin λ, sin φ) at geodetic
    /// latitude φ and longitude λ (NIMA TR8350.2 eq 4-14 differentiated: the normal of the
    /// surface through a point of geodetic coordinates (φ, λ, h)), with the point built by the
    /// forward transformation; north = the derivative of that normal in φ,
    /// (−sin φ cos λ, −sin φ sin λ, cos φ). Tolerance 1e-12: Bowring's one-iteration latitude
    /// is good to 4e-9 rad at 3000 km (module `geodesy`) and far better near the ground, where
    /// these points are; 1e-12 is ~100 ulp of the unit vectors' components.
    #[test]
    fn geodetic_table_angles_from_the_ellipsoid_normal() {
        use crate::models::geodesy::wgs84_position;
        let table = |pitch: f64, az: f64, frame| Command::Table {
            time_s: &[0.0],
            pitch_rad: &[0.0],
            azimuth_rad: &[0.0],
            t0_s: 0.0,
            pitch_bias_rad: pitch,
            azimuth_bias_rad: az,
            frame,
        };
        let none = Vector3::zeros();
        let pi2 = std::f64::consts::FRAC_PI_2;
        // SS-520's pad (31.25° N), Esrange (67.9° N), a southern site, 250 km up.
        for (lat_deg, lon_deg, h) in [
            (31.2518, 131.079, 276.0),
            (67.8933, 21.1067, 328.0),
            (-2.3167, -44.3667, 250e3),
        ] {
            let (la, lo) = (f64::to_radians(lat_deg), f64::to_radians(lon_deg));
            let r = wgs84_position(la, lo, h);
            let normal = Vector3::new(la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin());
            let north = Vector3::new(-la.sin() * lo.cos(), -la.sin() * lo.sin(), la.cos());
            let up = table(pi2, 0.0, Frame::Geodetic).direction(0.0, &r, &none);
            assert!((up - normal).norm() < 1e-12, "{lat_deg}: {up} vs {normal}");
            let n = table(0.0, 0.0, Frame::Geodetic).direction(0.0, &r, &none);
            assert!((n - north).norm() < 1e-12, "{lat_deg}: {n} vs {north}");
            // The geocentric frame's vertical is r itself, which the normal is not: they differ
            // by the angle between geodetic and geocentric latitude (0.17° at 31° N).
            let upc = table(pi2, 0.0, Frame::Geocentric).direction(0.0, &r, &none);
            assert!((upc - r / r.norm()).norm() < 1e-15);
            let dev = upc.dot(&normal).acos().to_degrees();
            assert!(dev > 0.01, "{lat_deg}: {dev}°");
        }
        // On the equator and at the pole the normal is along r: the two frames agree.
        for r in [
            wgs84_position(0.0, 0.7, 1e3),
            wgs84_position(pi2, 0.0, 1e3),
            wgs84_position(-pi2, 0.0, 1e3),
        ] {
            for (p, a) in [(pi2, 0.0), (0.3, 0.0), (0.1, 1.2)] {
                let g = table(p, a, Frame::Geodetic).direction(0.0, &r, &none);
                let c = table(p, a, Frame::Geocentric).direction(0.0, &r, &none);
                assert!((g - c).norm() < 1e-12, "{r}: {g} vs {c}");
            }
        }
    }

    /// Breakpoints of a kick from the stage's ignition, and of a table from lift-off, shifted.
    #[test]
    fn breakpoints() {
        let mut k = Programme::new(Law::PitchKick {
            start_s: 2.0,
            duration_s: 3.0,
            angle_rad: 0.1,
            azimuth_rad: None,
        });
        assert_eq!(k.breakpoints_s(10.0), vec![12.0, 15.0]);
        k.time_shift_s = 0.5;
        assert_eq!(k.breakpoints_s(10.0), vec![12.5, 15.5]);
        let t = Programme::new(Law::Table {
            time_from: TimeFrom::Liftoff,
            time_s: vec![0.0, 4.0],
            pitch_rad: vec![1.0, 1.0],
            azimuth_rad: vec![0.0, 0.0],
        });
        assert_eq!(t.breakpoints_s(10.0), vec![0.0, 4.0]);
    }
}
