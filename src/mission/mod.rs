//! Mission files: the raw TOML form ([`MissionFile`], every key with its unit in the name,
//! unknown keys rejected) and the validated, SI-unit [`Mission`] the simulator trusts.
//!
//! Degrees, kilometres and optional defaults are converted here, once.
//!
//! Layout: `file` holds the serde structs as read from TOML (re-exported here); `rules` the
//! range rules ([`Rule`], [`limits`]) and the `Check` that collects every error of a file, so
//! one run reports them all; one module per section validates it into its part of the
//! [`Mission`] (`site_launch`, `environment` with the wind, `aero`, `integrator`, `stages`
//! with liquid stages and thrust curves, `steering`, `dispersions`), called in file order by
//! [`Mission::from_file`].

mod aero;
mod dispersions;
mod environment;
mod file;
mod integrator;
pub mod overrides;
mod rules;
mod site_launch;
mod stages;
mod steering;

pub use environment::MAX_WIND_SPEED_M_S;
pub use file::{
    AeroDispersionsFile, AeroFile, AtmosphereKind, CdTableFile, DepartureKind,
    EnvironmentDispersionsFile, EnvironmentFile, HeldAttitudeFile, IntegratorFile,
    LaunchDispersionsFile, LaunchFile, LiquidFile, MissionFile, Numbers, PayloadFile, SiteFile,
    StageDispersionsFile, StageFile, SteeringFile, SteeringLawKind, ThrustCurveFile, TimeFromFile,
    WindFile, WindModelKind,
};
pub(crate) use rules::show_bound;
pub use rules::{areal_mass_holds, areal_mass_ok, limits, Rule};

use crate::dispersion::Dispersion;
use crate::error::{Error, Result};
use crate::models::aero::Drag;
use crate::models::atmosphere::AtmosphereModel;
use crate::models::gravity::Gravity;
use crate::models::wind::Wind;
use crate::numerics::integrate::Settings;
use crate::vehicle::Vehicle;
use rules::{ignition_delay_ok, Check};
use std::path::{Path, PathBuf};

/// Default orbit threshold: a flight is "orbit" when its osculating perigee at last burnout is
/// at least this high, km (issue "Flight core").
pub const DEFAULT_ORBIT_THRESHOLD_KM: f64 = 150.0;
/// Default hold time of the thesis's launch convention, s (`docs/model.md` §8).
pub const DEFAULT_HOLD_TIME_S: f64 = 5.0;
/// Default relative tolerance of the integrator.
pub const DEFAULT_RTOL: f64 = 1e-9;
/// Default absolute tolerance of the integrator (m, m/s, kg alike).
pub const DEFAULT_ATOL: f64 = 1e-6;
/// Smallest initial speed accepted for `departure = "speed"`, m/s: below it the thrust
/// direction (along the relative velocity) is ill-defined; use `hold` instead.
pub const MIN_INITIAL_SPEED_M_S: f64 = 0.1;

/// How the vehicle leaves the pad, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Departure {
    /// From rest; relative velocity held along the launch direction for this long, s.
    Hold {
        /// Hold time, s.
        time_s: f64,
    },
    /// From rest along a rail of this length, m.
    Rail {
        /// Rail length, m.
        length_m: f64,
    },
    /// With this Earth-relative speed along the launch direction, m/s.
    Speed {
        /// Initial speed, m/s.
        speed_m_s: f64,
    },
}

/// A validated mission, SI units. Its fields are read through the getters of the same names
/// (`mission.vehicle()`, `mission.elevation_rad()`, …) and changed only through the checked
/// `with_*` methods, so a `Mission` always satisfies the mission-file rules.
#[derive(Debug, Clone)]
pub struct Mission {
    /// Mission name.
    pub(crate) name: String,
    /// The file it came from, if any.
    pub(crate) source: Option<PathBuf>,
    /// The figure of the Earth the site, altitudes and ranges are measured on.
    pub(crate) figure: crate::models::geodesy::Figure,
    /// Site latitude, rad: geocentric on the sphere, geodetic on WGS-84.
    pub(crate) latitude_rad: f64,
    /// Site longitude, rad.
    pub(crate) longitude_rad: f64,
    /// Site altitude above the figure, m.
    pub(crate) altitude_m: f64,
    /// Launch elevation, rad.
    pub(crate) elevation_rad: f64,
    /// Launch azimuth, rad.
    pub(crate) azimuth_rad: f64,
    /// How the vehicle leaves the pad.
    pub(crate) departure: Departure,
    /// Atmosphere choice.
    pub(crate) atmosphere: AtmosphereKind,
    /// Gravity field.
    pub(crate) gravity: Gravity,
    /// Drag model.
    pub(crate) drag: Drag,
    /// Wind (still air unless `[environment.wind]` is given).
    pub(crate) wind: Wind,
    /// Integrator settings.
    pub(crate) integrator: Settings,
    /// Stages and payload.
    pub(crate) vehicle: Vehicle,
    /// Orbit threshold on the osculating perigee altitude, m.
    pub(crate) orbit_threshold_m: f64,
    /// Earth rotation rate, rad/s (0 when `earth_rotation = false`).
    pub(crate) earth_rotation_rad_s: f64,
    /// Things the user must know that are not errors (mass-model validity warnings).
    pub(crate) warnings: Vec<String>,
    /// Monte Carlo dispersions, in a fixed order (launch, stages bottom first, environment,
    /// aerodynamics).
    pub(crate) dispersions: Vec<Dispersion>,
}

impl Mission {
    // Read-only access.

    /// Mission name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file it came from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// The figure of the Earth the site, altitudes and ranges are measured on.
    pub fn figure(&self) -> crate::models::geodesy::Figure {
        self.figure
    }

    /// Site latitude, rad: geocentric on the sphere, geodetic on WGS-84.
    pub fn latitude_rad(&self) -> f64 {
        self.latitude_rad
    }

    /// Site longitude, rad.
    pub fn longitude_rad(&self) -> f64 {
        self.longitude_rad
    }

    /// Site altitude, m.
    pub fn altitude_m(&self) -> f64 {
        self.altitude_m
    }

    /// Launch elevation, rad.
    pub fn elevation_rad(&self) -> f64 {
        self.elevation_rad
    }

    /// Launch azimuth, rad.
    pub fn azimuth_rad(&self) -> f64 {
        self.azimuth_rad
    }

    /// How the vehicle leaves the pad.
    pub fn departure(&self) -> Departure {
        self.departure
    }

    /// Atmosphere choice.
    pub fn atmosphere(&self) -> AtmosphereKind {
        self.atmosphere
    }

    /// Gravity field.
    pub fn gravity(&self) -> Gravity {
        self.gravity
    }

    /// Drag model.
    pub fn drag(&self) -> &Drag {
        &self.drag
    }

    /// Wind (still air unless `[environment.wind]` is given).
    pub fn wind(&self) -> &Wind {
        &self.wind
    }

    /// Integrator settings.
    pub fn integrator(&self) -> &Settings {
        &self.integrator
    }

    /// Stages and payload.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// Orbit threshold on the osculating perigee altitude, m.
    pub fn orbit_threshold_m(&self) -> f64 {
        self.orbit_threshold_m
    }

    /// Earth rotation rate, rad/s (0 when `earth_rotation = false`).
    pub fn earth_rotation_rad_s(&self) -> f64 {
        self.earth_rotation_rad_s
    }

    /// Things the user must know that are not errors (mass-model validity warnings).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Monte Carlo dispersions, in a fixed order (launch, stages bottom first, environment,
    /// aerodynamics).
    pub fn dispersions(&self) -> &[Dispersion] {
        &self.dispersions
    }

    /// Reads, parses and validates a mission file.
    pub fn load(path: &Path) -> Result<Mission> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::input(path, format!("cannot read the mission file: {e}")))?;
        Self::parse(&text, Some(path))
    }

    /// Parses and validates mission text; `path` names it in errors.
    pub fn parse(text: &str, path: Option<&Path>) -> Result<Mission> {
        let shown = path.unwrap_or(Path::new("<mission>"));
        let file: MissionFile = toml::from_str(text)
            .map_err(|e| Error::input(shown, e.to_string().trim_end().to_string()))?;
        Mission::from_file(file, path)
    }

    /// Validates a parsed file: every section is checked and every error collected, so one
    /// run reports them all.
    pub fn from_file(f: MissionFile, path: Option<&Path>) -> Result<Mission> {
        let shown = path.unwrap_or(Path::new("<mission>")).to_path_buf();
        let mut v = Check::new();
        let site = site_launch::site_of(&f.site, &mut v);
        let launch = site_launch::launch_of(&f.launch, &mut v);
        let orbit_threshold_km = f.orbit_threshold_km.unwrap_or(DEFAULT_ORBIT_THRESHOLD_KM);
        v.range("orbit_threshold_km", orbit_threshold_km, -6378.0, 1e6);
        let env = environment::environment_of(&f.environment, &mut v);
        let drag = aero::drag_of(&f.aerodynamics, &mut v);
        let integrator = integrator::integrator_of(&f.integrator, &mut v);
        stages::check_payload(&f.payload, &mut v);
        let st = stages::stages_of(
            &f.stages,
            f.payload.mass_kg,
            f.launch.azimuth_deg,
            path,
            &mut v,
        );
        let dispersions = dispersions::dispersions_of(&f, &mut v);
        v.finish(&shown)?;
        let vehicle = stages::vehicle_of(st.stages, &f.payload);
        let p = &vehicle.payload;
        if let Err(e) = rules::areal_mass_ok("payload.mass_kg", p.mass_kg, p.reference_area_m2) {
            v.errors.push(e);
        }
        steering::hold_windows(&vehicle, &st.holds, &mut v);
        v.finish(&shown)?;
        Ok(Mission {
            name: f.name,
            source: path.map(Path::to_path_buf),
            figure: site.figure,
            latitude_rad: site.latitude_rad,
            longitude_rad: site.longitude_rad,
            altitude_m: site.altitude_m,
            elevation_rad: launch.elevation_rad,
            azimuth_rad: launch.azimuth_rad,
            departure: launch.departure,
            atmosphere: env.atmosphere,
            gravity: env.gravity,
            drag,
            wind: env.wind,
            integrator,
            vehicle,
            orbit_threshold_m: orbit_threshold_km * 1e3,
            warnings: st.warnings,
            dispersions,
            earth_rotation_rad_s: env.earth_rotation_rad_s,
        })
    }

    /// The same mission with the integrator's relative and/or absolute tolerance replaced,
    /// checked by the rules of `integrator.rtol` and `integrator.atol` ([`limits::RTOL`],
    /// [`limits::ATOL`]); `None` keeps the current value.
    pub fn with_integrator(mut self, rtol: Option<f64>, atol: Option<f64>) -> Result<Mission> {
        let mut errors = Vec::new();
        for (key, x, rule, slot) in [
            (
                "integrator.rtol",
                rtol,
                limits::RTOL,
                &mut self.integrator.rtol,
            ),
            (
                "integrator.atol",
                atol,
                limits::ATOL,
                &mut self.integrator.atol,
            ),
        ] {
            if let Some(x) = x {
                match rule.check(key, x) {
                    Ok(x) => *slot = x,
                    Err(e) => errors.push(e),
                }
            }
        }
        if errors.is_empty() {
            Ok(self)
        } else {
            Err(Error::Invalid(errors.join("; ")))
        }
    }

    /// The same mission with the integrator's smallest step replaced (> 0, s): below it a
    /// flight fails with a step-size underflow.
    pub fn with_min_step_s(mut self, h_min_s: f64) -> Result<Mission> {
        self.integrator.h_min = Rule::Positive
            .check("integrator minimum step (s)", h_min_s)
            .map_err(Error::Invalid)?;
        Ok(self)
    }

    /// The same mission with stage `stage_index`'s (0-based) ignition delay replaced, checked
    /// by the rule of the file's `ignition_delay_s` (≥ 0, and 0 for the first stage).
    pub fn with_ignition_delay(mut self, stage_index: usize, s: f64) -> Result<Mission> {
        self.set_ignition_delay(stage_index, s)?;
        Ok(self)
    }

    /// [`Mission::with_ignition_delay`] in place (unchanged on an error).
    pub fn set_ignition_delay(&mut self, stage_index: usize, s: f64) -> Result<()> {
        let n = self.vehicle.stages.len();
        if stage_index >= n {
            return Err(Error::Invalid(format!(
                "{}: there is no stage {} (the vehicle has {n})",
                self.name,
                stage_index + 1
            )));
        }
        ignition_delay_ok(stage_index, s).map_err(Error::Invalid)?;
        self.vehicle.stages[stage_index].ignition_delay_s = s;
        Ok(())
    }

    /// The same mission with the launch elevation replaced, degrees, checked by the rule of
    /// `launch.elevation_deg` ((0, 90]).
    pub fn with_elevation_deg(mut self, deg: f64) -> Result<Mission> {
        limits::ELEVATION_DEG
            .check("launch.elevation_deg", deg)
            .map_err(Error::Invalid)?;
        self.elevation_rad = deg.to_radians();
        Ok(self)
    }

    /// The stages as the design tools see them (propellant, structure, Isp), bottom first.
    pub fn design_stages(&self) -> Vec<crate::design::RocketStage> {
        self.vehicle
            .stages
            .iter()
            .map(|s| {
                crate::design::RocketStage::new(
                    s.propellant_mass_kg,
                    s.structural_mass_kg,
                    s.engine.isp_s,
                )
            })
            .collect()
    }

    /// The atmosphere model object for this mission.
    pub fn atmosphere_model(&self) -> AtmosphereModel {
        match self.atmosphere {
            AtmosphereKind::Thesis => AtmosphereModel::thesis(),
            AtmosphereKind::Ussa76 => AtmosphereModel::ussa76(),
            AtmosphereKind::Vacuum => AtmosphereModel::Vacuum,
        }
    }

    /// Whether `model` is what [`Mission::atmosphere_model`] builds for this mission (the
    /// models take no parameters: the kind decides), so a simulation rebuilt in place keeps it.
    pub fn atmosphere_model_is(&self, model: &AtmosphereModel) -> bool {
        matches!(
            (self.atmosphere, model),
            (AtmosphereKind::Thesis, AtmosphereModel::Thesis(_))
                | (AtmosphereKind::Ussa76, AtmosphereModel::Ussa76(_))
                | (AtmosphereKind::Vacuum, AtmosphereModel::Vacuum)
        )
    }
}
