//! SS-520-5 (issue 10 §2): `missions/ss520-5.toml` flown at the published event times, with the
//! launch elevation and the held pitch solved by `vsb tune --free` for the achieved perigee,
//! compared with the PUBLISHED values (docs/sources/ss520-5.md); and `vsb tune --free` itself
//! checked against independent answers (the existing ignition-delay solver, a brute-force scan,
//! re-flying the written file).

use serde_json::Value;
use std::path::Path;
use vsb::sim::{FlyOptions, Simulation, Until};
use vsb::tune::free::{free_mission_text, solve_free, Free};
use vsb::tune::{self, Rule};
use vsb::Mission;

fn vsb(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_vsb"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run vsb")
}

fn json_of(o: &std::process::Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("stdout is one JSON object")
}

fn mission_text(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions")
            .join(name),
    )
    .unwrap()
}

fn event<'a>(run: &'a Value, name: &str) -> &'a Value {
    run["events"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == name)
        .unwrap_or_else(|| panic!("no event {name}"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

/// The published sequence (issue 10 §2, [S14] in docs/sources/ss520-5.md) is what is flown:
/// every event at its published time, to the integrator's event location (1e-6 s).
#[test]
fn events_at_the_published_times() {
    let run = json_of(&vsb(&["run", "--json", "missions/ss520-5.toml"]));
    for (name, t) in [
        ("stage 1 burnout", 31.7),
        ("stage 1 separation", 68.0),
        ("stage 2 ignition", 180.0),
        ("stage 2 burnout", 204.4),
        ("stage 2 separation", 235.0),
        ("stage 3 ignition", 238.0),
        ("stage 3 burnout", 263.6),
        ("payload separation", 450.0),
    ] {
        let got = f(&event(&run, name)["time_s"]);
        assert!((got - t).abs() < 1e-6, "{name}: {got} s, published {t} s");
    }
}

/// The flight against the published orbit and events (each tolerance says why).
#[test]
fn flight_against_the_published_values() {
    let run = json_of(&vsb(&["run", "--json", "missions/ss520-5.toml"]));
    let orbit = &run["orbit"];
    // Perigee 187 km (S10, the achieved orbit): SOLVED by vsb tune (elevation for this
    // perigee, residual < 1 m by the solver's own acceptance). 0.01 km = 10x that.
    let hp = f(&orbit["perigee_altitude_km"]);
    assert!((hp - 187.0).abs() < 0.01, "perigee {hp} km");
    // Inclination 31° (S10, rounded to the degree: ±0.5°; Grokipedia 30.9°). Not solved:
    // set by the due-east azimuth assumption and the site latitude.
    let inc = f(&orbit["inclination_deg"]);
    assert!((inc - 31.0).abs() < 0.5, "inclination {inc}°");
    // Stage-3 burnout speed ≈ 8.1 km/s (issue 10 §2), given to 0.1 km/s: ±0.05 km/s.
    let v3 = f(&event(&run, "stage 3 burnout")["speed_inertial_m_s"]);
    assert!((v3 - 8100.0).abs() < 50.0, "stage-3 burnout {v3} m/s");
    // Stage-1 burnout ≈ 2.0 km/s (±0.05, one unit of the last digit) at ≈ 26 km. The speed
    // is read as inertial (the relative one is 1.87 km/s); the altitude comes 1.5 km low
    // (Cd and thrust shape assumed, docs/sources/ss520-5.md): 2 km allowed, i.e. 8 %.
    let s1 = event(&run, "stage 1 burnout");
    let v1 = f(&s1["speed_inertial_m_s"]);
    let h1 = f(&s1["altitude_km"]);
    assert!((v1 - 2000.0).abs() < 50.0, "stage-1 burnout {v1} m/s");
    assert!((h1 - 26.0).abs() < 2.0, "stage-1 burnout at {h1} km");
    // Apogee: loosely, because it follows from the burnout speed with ∂h_a/∂v = 4a²v/μ
    // ≈ 4.2 km per m/s at this orbit (vis-viva at a perigee burnout), while ∂h_p/∂v = 0 there.
    // Independent check (analytic): vis-viva at the published perigee with the published
    // burnout speed 8.1 ± 0.05 km/s gives the apogee band below; the flight must sit in it.
    let mu = vsb::consts::MU_EARTH_M3_S2;
    let re = vsb::consts::R_EARTH_M;
    // Perigee radius over R_E (the osculating altitudes' convention): a burnout at φ = 0 is
    // the perigee.
    let rb = re + 187e3;
    let apogee_km = |v: f64| {
        let a = 1.0 / (2.0 / rb - v * v / mu);
        (2.0 * a - rb - re) / 1e3
    };
    let (lo, hi) = (apogee_km(8050.0), apogee_km(8150.0));
    let ha = f(&orbit["apogee_altitude_km"]);
    assert!(lo < ha && ha < hi, "apogee {ha} km outside [{lo}, {hi}] km");
    // Against the achieved 2012 km (S10) vsb is low: 153 m/s of burnout speed (1.9 %, within
    // the unpublished Isp and masses' uncertainty). Pinned to the documented shortfall
    // (30–35 %), so a change of the model shows here and in the README.
    let deficit = (2012.0 - ha) / 2012.0;
    assert!((0.30..0.35).contains(&deficit), "apogee {ha} km, {deficit}");
    // Altitude at satellite separation (450 s): 205 km planned (S13, a weak source, not used
    // for any fit): within 2 km (1 %).
    let h_sep = f(&event(&run, "payload separation")["altitude_km"]);
    assert!((h_sep - 205.0).abs() < 2.0, "separation at {h_sep} km");
}

/// The mission's solved angles are a solution of the command in its comments: re-solving from
/// the file gives the same values (to the solver's tolerances), and the file's values give
/// perigee 187 km and φ = 0 at burnout by the definition of the root.
#[test]
fn mission_angles_are_the_tune_solution() {
    let text = mission_text("ss520-5.toml");
    assert!(text.contains(
        "SOLVED by `vsb tune missions/ss520-5.toml --free 'launch.elevation_deg=70..90' --free \
         'stage[1].steering.pitch_deg,stage[2].steering.pitch_deg=-30..30' --target \
         perigee-km=187 --inner-target fpa-inertial`"
    ));
    let t = solve_free(
        &text,
        None,
        &[
            Free::parse("launch.elevation_deg=70..90").unwrap(),
            Free::parse("stage[1].steering.pitch_deg,stage[2].steering.pitch_deg=-30..30").unwrap(),
        ],
        &Rule::PerigeeAltitude(187e3),
        Some(&Rule::FlightPathAngleInertial),
        Default::default(),
    )
    .unwrap();
    let m = Mission::parse(&text, None).unwrap();
    // Tolerances: the root solves stop at 1e-8° (FREE_XTOL); 1e-6° allows the outer root to
    // land on the other side of its bracket from the same start.
    assert!((t.values[0].value - m.elevation_rad().to_degrees()).abs() < 1e-6);
    assert!((t.values[1].value - t.values[1].nominal.unwrap()).abs() < 1e-6);
    assert!((t.elements.perigee_altitude_m() - 187e3).abs() < 1.0);
    assert!(t.flight_path_angle_inertial_deg.abs() < 1e-6);
}

/// One free key against an independent solver: `--free stage[2].ignition_delay_s` solves the
/// same problem as the ignition-delay tuner (`vsb::tune::tune`, checked against the thesis
/// in tests/tune.rs) by another code path (text overrides vs `Mission::with_ignition_delay`).
#[test]
fn free_delay_agrees_with_the_delay_tuner() {
    let text = mission_text("vsb30-3.toml");
    let m = Mission::parse(&text, None).unwrap();
    for rule in [
        Rule::FlightPathAngle,
        Rule::MaxPerigee,
        Rule::PerigeeAltitude(120e3),
    ] {
        let a = tune::solve_ignition_delay(&m, &rule).unwrap();
        let b = solve_free(
            &text,
            None,
            &[Free::parse("stage[2].ignition_delay_s=0..3600").unwrap()],
            &rule,
            None,
            Default::default(),
        )
        .unwrap();
        // Roots to 1e-8 s in both; a maximum to 1e-4 s (delay tuner) and 1e-5 (free): the
        // flat maximum agrees to their sum, the perigee there to 1 m.
        let tol = if rule == Rule::MaxPerigee { 2e-4 } else { 1e-6 };
        assert!(
            (a.ignition_delay_s - b.values[0].value).abs() < tol,
            "{rule:?}: delay tuner {} s, free {} s",
            a.ignition_delay_s,
            b.values[0].value
        );
        assert!((a.elements.perigee_altitude_m() - b.elements.perigee_altitude_m()).abs() < 1.0);
    }
}

/// A brute-force scan of the held pitch (both upper stages, one value) brackets the
/// inertial-φ root and the perigee maximum that Brent finds, to the scan's resolution.
#[test]
fn free_pitch_agrees_with_a_scan() {
    let text = mission_text("ss520-5.toml");
    let key = "stage[1].steering.pitch_deg,stage[2].steering.pitch_deg";
    let fly_at = |p: f64| {
        let o = vec![
            vsb::mission::overrides::Override::set("stage[1].steering.pitch_deg", p),
            vsb::mission::overrides::Override::set("stage[2].steering.pitch_deg", p),
        ];
        let (m, _) = Mission::parse_with_values(&text, None, &o).unwrap();
        Simulation::new(m)
            .fly(&FlyOptions {
                until: Until::Burnout,
                ..Default::default()
            })
            .unwrap()
    };
    // Scan -3°..2° in 0.1° steps (51 flights).
    let grid: Vec<f64> = (0..=50).map(|i| -3.0 + 0.1 * i as f64).collect();
    let fl: Vec<_> = grid.iter().map(|&p| fly_at(p)).collect();
    let fpa: Vec<f64> = fl
        .iter()
        .map(|f| f.burnout.flight_path_angle_inertial_rad())
        .collect();
    let hp: Vec<f64> = fl.iter().map(|f| f.elements.perigee_altitude_m()).collect();
    let i = fpa.windows(2).position(|w| w[0] * w[1] <= 0.0).unwrap();
    // Linear interpolation of the scan's sign change.
    let root_scan = grid[i] + 0.1 * fpa[i] / (fpa[i] - fpa[i + 1]);
    let k = (0..hp.len())
        .max_by(|&a, &b| hp[a].total_cmp(&hp[b]))
        .unwrap();
    let solve = |rule: Rule| {
        solve_free(
            &text,
            None,
            &[Free::parse(&format!("{key}=-30..30")).unwrap()],
            &rule,
            None,
            Default::default(),
        )
        .unwrap()
        .values[0]
            .value
    };
    let root = solve(Rule::FlightPathAngleInertial);
    // φ is smooth in the pitch: the interpolation's error is O(h²·φ''/φ'), < 0.01° at h = 0.1°.
    assert!(
        (root - root_scan).abs() < 0.01,
        "Brent {root}°, scan {root_scan}°"
    );
    let best = solve(Rule::MaxPerigee);
    // The maximum lies within one scan step of the best grid point.
    assert!(
        (best - grid[k]).abs() <= 0.1 + 1e-9,
        "Brent {best}°, scan {}°",
        grid[k]
    );
    let max_scan = hp[k];
    let at_best = fly_at(best).elements.perigee_altitude_m();
    assert!(
        at_best >= max_scan - 1e-3,
        "{at_best} m < scan {max_scan} m"
    );
}

/// `--write` keeps the file's comments, marks each solved key SOLVED with the command, and the
/// written file flies to the solution; a second solve replaces the note, not appends.
#[test]
fn written_text_flies_to_the_solution_and_notes_once() {
    let text = mission_text("vsb30-3.toml");
    let free = [Free::parse("launch.elevation_deg=60..89").unwrap()];
    let t = solve_free(
        &text,
        None,
        &free,
        &Rule::ApogeeAltitude(600e3),
        None,
        Default::default(),
    )
    .unwrap();
    let once = free_mission_text(&text, &t, "`cmd`").unwrap();
    let twice = free_mission_text(&once, &t, "`cmd`").unwrap();
    assert_eq!(once, twice);
    assert_eq!(once.matches("SOLVED by `cmd`").count(), 1);
    let m = Mission::parse(&once, None).unwrap();
    let fl = Simulation::new(m)
        .fly(&FlyOptions {
            until: Until::Burnout,
            ..Default::default()
        })
        .unwrap();
    // Definition of the root: apogee 600 km (the solver accepts ≤ 1 m in radius).
    assert!((fl.elements.apogee_altitude_m() - 600e3).abs() < 1.0);
    // Every other line of the file is unchanged.
    let changed: Vec<_> = text
        .lines()
        .zip(once.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed.len(), 1, "{changed:?}");
    assert!(changed[0].1.starts_with("elevation_deg = "), "{changed:?}");
}

/// Bad `--free` input: one clear error, exit 2, nothing written.
#[test]
fn cli_free_errors_are_exit_2() {
    let dir = std::env::temp_dir().join(format!("vsb-ss520-5-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.toml");
    let out_s = out.to_str().unwrap();
    for (args, says) in [
        (vec!["--free", "launch.elevation_deg=90..60"], "LO < HI"),
        (
            vec!["--free", "launch.elevation=60..89"],
            "unknown field `elevation`",
        ),
        (
            vec!["--free", "launch.elevation_deg=95..99"],
            "elevation_deg",
        ),
        (
            vec![
                "--free",
                "launch.elevation_deg",
                "--free",
                "launch.azimuth_deg",
            ],
            "--inner-target",
        ),
        (
            vec!["--free", "launch.elevation_deg", "--also-elevation"],
            "cannot be used",
        ),
    ] {
        let mut a = vec!["tune", "missions/vsb30-3.toml", "--write", out_s];
        a.extend(args.iter());
        let o = vsb(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {out:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `vsb tune --free --json`: the solved values and the burnout orbit.
#[test]
fn cli_free_json() {
    let j = json_of(&vsb(&[
        "tune",
        "missions/vsb30-3.toml",
        "--free",
        "stage[2].ignition_delay_s",
        "--target",
        "fpa",
        "--json",
    ]));
    assert_eq!(j["free"][0]["key"], "stage[2].ignition_delay_s");
    assert_eq!(j["free"][0]["target"], "fpa");
    assert_eq!(f(&j["free"][0]["nominal"]), 48.0);
    assert!(f(&j["flight_path_angle_deg"]).abs() < 1e-6);
    assert!(j["orbit"]["perigee_altitude_km"].is_number());
}
