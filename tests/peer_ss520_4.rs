//! A peer's case (issue 10 §3): OpenTsiolkovsky's bundled SS-520-4 example flown by vsb
//! (`missions/peers/ss520-4.toml`; docs/sources/opentsiolkovsky-ss520-4.md).
//!
//! Three kinds of expected value, none taken from vsb's output:
//! * the peer's **published output** (its docs/output.md and docs/quick-start.md), compared
//!   where both programs fly the same model — the stage-1 ascent up to separation;
//! * the peer's **inputs**, analytically: event times (sums of its stage-relative times) and
//!   burnout masses (initial mass − ∫F_vac dt / (Isp g0) over its thrust tables);
//! * after separation, where the peer flies a ballistic-coefficient coast that vsb does not
//!   have, an **independent method**: `missions/peers/ss520-4/sketch.py`, a separate
//!   fixed-step RK4 re-implementation of the same inputs with vsb's drag model, in the peer's
//!   (geodetic) attitude frame, which vsb uses on `figure = "wgs84"` (its numbers are in the
//!   source note's table).

use std::path::Path;
use std::process::Command;

/// Standard gravity, m/s² (the peer's mass flow F/(Isp g0); vsb's G0 is the same constant).
const G0: f64 = 9.80665;

fn flight() -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_vsb"))
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")))
        .args(["run", "missions/peers/ss520-4.toml", "--json"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "vsb run failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap()
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// The event named `name` (the `occurrence`-th, 0-based).
fn event<'a>(f: &'a serde_json::Value, name: &str, occurrence: usize) -> &'a serde_json::Value {
    f["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["name"] == name)
        .nth(occurrence)
        .unwrap_or_else(|| panic!("no event {name:?} #{occurrence}"))
}

/// Max q against the peer's published summary (docs/output.md at commit 1f25082: 108 595.0 Pa
/// at 21.52 s). Up to max q both programs fly the same inputs and model; what differs (the
/// peer's normal force CNα 0.2/rad at ~1° angle of attack, its axial force along the body axis,
/// pad release vs a 0.1 m rail, RK4 at 0.1 s) is below 0.1 %: achieved +0.062 % and +0.022 s,
/// bounded at 0.3 % and 0.1 s (one peer time step).
#[test]
fn max_q_is_the_peers() {
    let f = flight();
    let q = num(&f, "max_dynamic_pressure_kpa");
    let t = num(&f, "max_dynamic_pressure_time_s");
    let (q_peer, t_peer) = (108.595, 21.52);
    assert!(
        ((q - q_peer) / q_peer).abs() < 3e-3,
        "max q {q} kPa vs the peer's {q_peer}"
    );
    assert!(
        (t - t_peer).abs() < 0.1,
        "max q at {t} s vs the peer's {t_peer}"
    );
}

/// The timeline and the propellant burnt are the peer's inputs: stage-relative times summed
/// (stage 1 separates at 31.7 s — the peer's published release time — stage 2 ignites 138.3 s
/// later and burns to 161.7 s stage time, separates at 228 s stage time; stage 3 burns 25.6 s),
/// and burnout masses from the peer's thrust tables integrated by hand (piecewise linear, so the
/// trapezoid rule is exact) with its mass flow F_vac/(Isp g0). Event times are exact to
/// 1e-9 s: vsb schedules them, it does not search for them.
#[test]
fn timeline_and_burnt_masses_are_the_peers_inputs() {
    let f = flight();
    let s2 = 31.7;
    let s3 = s2 + 228.0;
    for (name, k, t) in [
        ("stage 1 burnout", 0, 31.7),
        ("stage 1 separation", 0, s2),
        ("stage 2 ignition", 0, s2 + 138.3),
        ("stage 2 burnout", 0, s2 + 161.7),
        ("stage 2 separation", 0, s3),
        ("stage 3 ignition", 0, s3),
        ("stage 3 burnout", 0, s3 + 25.6),
    ] {
        let got = num(event(&f, name, k), "time_s");
        assert!((got - t).abs() < 1e-9, "{name} at {got} s, inputs say {t}");
    }
    // ∫F dt over each burn, N s, from the peer's tables (SS520-4-{1,2,3}_thrust.csv).
    let i1 = (160e3 + 100e3) / 2.0 * 10.0 + (100e3 + 50e3) / 2.0 * 20.0 + (50e3 + 20e3) / 2.0 * 1.7;
    let f2_end = 24_500.0 + (45_500.0 - 24_500.0) * (162.0 - 161.7) / (162.0 - 138.3);
    let i2 = (45_500.0 + f2_end) / 2.0 * (161.7 - 138.3);
    let i3 = (13e3 + 2e3) / 2.0 * 25.6;
    let (m1, m2, m3) = (2200.0, 510.0, 86.0); // each stage alone, the peer's mass_initial_kg
    for (name, expected) in [
        ("stage 1 burnout", m1 + m2 + m3 - i1 / (190.0 * G0)),
        ("stage 2 burnout", m2 + m3 - i2 / (264.8 * G0)),
        ("stage 3 burnout", m3 - i3 / (264.8 * G0)),
    ] {
        let got = num(event(&f, name, 0), "mass_kg");
        // vsb integrates the mass with the rest of the state (rtol 1e-9, atol 1e-6 per step,
        // across the thrust table's kinks): achieved 2.1e-4 kg short on each of the three
        // burns, bounded at 1e-3 kg (1e-5 of the smallest burn's propellant, 73.9 kg).
        assert!(
            (got - expected).abs() < 1e-3,
            "{name}: {got} kg, the peer's inputs give {expected}"
        );
    }
    assert_eq!(f["outcome"], "suborbital");
}

/// After stage-1 separation the peer coasts with drag q/β, β = 100 kg/m² (its default
/// ballistic free flight), which vsb does not model, so vsb is compared there with the
/// independent sketch flown in vsb's model (`sketch.py`: vsb's drag, the peer's and vsb's
/// geodetic attitude frame): apogee 2279.09 km at 1164.77 s; vehicle impact T+2077.40 s at
/// 25.44956° N 150.44370° E; spent stage 1 T+210.64 s at 31.20280° N 131.41481° E; stage 2
/// T+471.79 s at 30.91054° N 133.24462° E. Achieved: apogee 0.0074 %, times ≤ 0.21 s,
/// positions ≤ 0.0005°. Bounds ~4–5× that: 0.05 %, 1 s on the
/// flat apogee, 0.7 s on the vehicle impact, 0.1 s on the stages', 0.002° (~200 m). The sketch's
/// own error is of that order: RK4 at 0.01 s without event location (impact up to 0.01 s late),
/// an exponential atmosphere above 86 km where vsb has the thesis's layers.
#[test]
fn after_separation_vsb_agrees_with_the_independent_sketch() {
    let f = flight();
    let apogee = num(&f, "apogee_altitude_km");
    assert!(
        ((apogee - 2279.09) / 2279.09).abs() < 5e-4,
        "apogee {apogee} km vs the sketch's 2279.09"
    );
    let t_apogee = num(&f, "apogee_time_s");
    assert!((t_apogee - 1164.77).abs() < 1.0, "apogee at {t_apogee} s");
    let imp = &f["impact"];
    let pos_ok = |v: &serde_json::Value, lat_key: &str, lon_key: &str, lat: f64, lon: f64| {
        let (a, b) = (num(v, lat_key), num(v, lon_key));
        assert!(
            (a - lat).abs() < 2e-3 && (b - lon).abs() < 2e-3,
            "{a}° N {b}° E vs the sketch's {lat}° N {lon}° E"
        );
    };
    assert!((num(imp, "time_s") - 2077.40).abs() < 0.7, "{imp}");
    pos_ok(imp, "latitude_deg", "longitude_deg", 25.44956, 150.44370);
    let spent = f["spent_stages"].as_array().unwrap();
    for (s, t, lat, lon) in [
        (&spent[0], 210.64, 31.20280, 131.41481),
        (&spent[1], 471.79, 30.91054, 133.24462),
    ] {
        assert_eq!(s["fate"], "impact", "{s}");
        assert!((num(s, "impact_time_s") - t).abs() < 0.1, "{s}");
        pos_ok(s, "impact_latitude_deg", "impact_longitude_deg", lat, lon);
    }
}

/// The peer's published apogee and impacts after separation are far from vsb's, in the
/// direction its ballistic coast predicts: drag q/β with β = 100 kg/m² stops the upper stack
/// and the spent stage 1 in the air at 15 km, so the peer's vehicle reaches less (1465.6 km,
/// docs/output.md) and lands sooner and nearer (T+1882.8 s, docs/quick-start.md), and its spent
/// stage 1 falls almost straight down (T+330.8 s at 31.245380° N 131.125613° E, 4.5 km from
/// the pad). The sketch with the peer's coast reproduces those to ~0.4 % and ~5 km (source
/// note); here the bounds only pin the sign and size of the documented gap, so that a change
/// to vsb that closed or reversed it would be seen and the note revisited.
#[test]
fn the_gap_to_the_peer_after_separation_is_the_documented_one() {
    let f = flight();
    let apogee = num(&f, "apogee_altitude_km");
    let ratio = apogee / 1465.643;
    assert!(
        (1.4..1.7).contains(&ratio),
        "apogee ratio to the peer {ratio}"
    );
    let t_imp = num(&f["impact"], "time_s");
    assert!(t_imp > 1882.8 + 100.0, "impact at {t_imp} s");
    let s1 = &f["spent_stages"][0];
    // vsb's spent stage 1 keeps its speed (CA q S drag) and falls tens of km downrange.
    let r = num(s1, "impact_range_km");
    assert!(r > 20.0 && num(s1, "impact_time_s") < 330.8 - 60.0, "{s1}");
}
