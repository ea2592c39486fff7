//! Dispersion statistics against known answers: exact binomial limits (a published table,
//! closed forms and direct binomial sums), order-statistic ranks against the binomial formula,
//! Sobol indices of the Ishigami function (analytic), standardized regression coefficients of
//! a linear model (analytic), impact-ellipse axes of a sampled bivariate normal (its known
//! covariance), the GeoJSON and KML footprints parsed back, and a Sobol study flown at 1 and 2
//! threads.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use vsb::mc::batch::{run_batch_with, Batch, RunOptions};
use vsb::mc::stats::binomial::{clopper_pearson, lower_bound, runs_needed, OrbitProbability};
use vsb::mc::stats::ellipse::{from_local_en, impact_ellipse};
use vsb::mc::stats::order::{distribution, lower_rank, runs_for_bound, upper_rank};
use vsb::mc::stats::sensitivity::{sensitivity, spearman};
use vsb::mc::stats::sobol::sobol_indices;
use vsb::Mission;

/// P(X ≥ k) for X ~ Binomial(n, p) by summing the probability mass function term by term
/// (logs of binomial coefficients accumulated exactly as sums of ln j): independent of the
/// incomplete beta function the library uses.
fn tail_at_least(k: u64, n: u64, p: f64) -> f64 {
    let ln_fact = |m: u64| (1..=m).map(|j| (j as f64).ln()).sum::<f64>();
    let (lf_n, lp, lq) = (ln_fact(n), p.ln(), (1.0 - p).ln());
    (k..=n)
        .map(|j| {
            let lc = lf_n - ln_fact(j) - ln_fact(n - j);
            let a = if j == 0 { 0.0 } else { j as f64 * lp };
            let b = if j == n { 0.0 } else { (n - j) as f64 * lq };
            (lc + a + b).exp()
        })
        .sum()
}

#[test]
fn clopper_pearson_matches_conover_table_and_closed_forms() {
    // Oracle: Conover (1999), *Practical Nonparametric Statistics*, 3rd ed., table A4 (exact
    // binomial limits), as quoted in docs/sources/clopper-pearson.md: 5 of 25 at 95 % gives
    // 0.068 to 0.407 (three decimals, so ±5e-4).
    let (lo, hi) = clopper_pearson(5, 25, 0.95);
    assert!(
        (lo - 0.068).abs() < 5e-4 && (hi - 0.407).abs() < 5e-4,
        "{lo} {hi}"
    );
    // Oracle: closed forms at the edges: k = 0 gives [0, 1 − (α/2)^(1/n)], k = n gives
    // [(α/2)^(1/n), 1] (0/20 → 0.1684, Newcombe 1998's example).
    let (lo, hi) = clopper_pearson(0, 20, 0.95);
    assert!(lo == 0.0 && (hi - (1.0 - 0.025f64.powf(1.0 / 20.0))).abs() < 1e-12);
    assert!((hi - 0.1684).abs() < 5e-5, "{hi}");
    let (lo, hi) = clopper_pearson(40, 40, 0.90);
    assert!(hi == 1.0 && (lo - 0.05f64.powf(1.0 / 40.0)).abs() < 1e-12);
}

#[test]
fn clopper_pearson_limits_solve_the_binomial_tail_equations() {
    // Oracle: the definition: the lower limit L has P(X ≥ k | L) = α/2 and the upper U has
    // P(X ≤ k | U) = α/2, checked with direct sums of the pmf (not the incomplete beta).
    for &(k, n, c) in &[
        (7u64, 30u64, 0.95),
        (81, 263, 0.95),
        (1, 29, 0.99),
        (99, 100, 0.9),
    ] {
        let (lo, hi) = clopper_pearson(k, n, c);
        let a2 = (1.0 - c) / 2.0;
        assert!(
            (tail_at_least(k, n, lo) - a2).abs() < 1e-9,
            "{k}/{n} lower {lo}"
        );
        assert!(
            ((1.0 - tail_at_least(k + 1, n, hi)) - a2).abs() < 1e-9,
            "{k}/{n} upper {hi}"
        );
        // One-sided bound: P(X ≥ k | L) = 1 − c.
        let l = lower_bound(k, n, c);
        assert!(
            (tail_at_least(k, n, l) - (1.0 - c)).abs() < 1e-9,
            "{k}/{n} bound {l}"
        );
    }
    let p = OrbitProbability::new(657, 1000, 0.95);
    assert!(p.clopper_pearson[0] < p.wilson[0] && p.lower_bound > p.clopper_pearson[0]);
}

#[test]
fn runs_needed_is_the_smallest_demonstrating_sample() {
    // Oracle: zero failures: n = ⌈ln(1 − c)/ln p⌉ (the success-run rule): 99.73 % at 90 %
    // needs 852 (the example), 95 % at 95 % needs 59, 99 % at 95 % 299.
    assert_eq!(runs_needed(0.9973, 0.90, 0), Some(852));
    assert_eq!(runs_needed(0.95, 0.95, 0), Some(59));
    assert_eq!(runs_needed(0.99, 0.95, 0), Some(299));
    // Oracle: with k failures, n is the smallest with P(X ≤ k | n, 1 − p) ≤ 1 − c, checked
    // with direct pmf sums at n and n − 1.
    for &(p, c, k) in &[
        (0.95, 0.95, 1u64),
        (0.95, 0.95, 2),
        (0.9, 0.9, 3),
        (0.99, 0.9, 1),
    ] {
        let n = runs_needed(p, c, k).unwrap();
        let at_most = |n: u64| 1.0 - tail_at_least(k + 1, n, 1.0 - p);
        assert!(at_most(n) <= 1.0 - c + 1e-12, "{p} {c} {k}: {n}");
        assert!(
            at_most(n - 1) > 1.0 - c,
            "{p} {c} {k}: {n} not the smallest"
        );
    }
    assert_eq!(runs_needed(1.0, 0.9, 0), None);
}

#[test]
fn order_statistic_ranks_match_the_binomial_formula() {
    // Oracle: P(x₍ᵣ₎ ≤ ξ_q) = P(Bin(n, q) ≥ r), P(x₍ₛ₎ ≥ ξ_q) = P(Bin(n, q) ≤ s − 1), by
    // direct sums: r is the largest rank, s the smallest, that reach the confidence.
    for &(n, q, c) in &[
        (20u64, 0.5, 0.95),
        (100, 0.05, 0.975),
        (300, 0.95, 0.9),
        (1000, 0.00135, 0.5),
    ] {
        if let Some(r) = lower_rank(n, q, c) {
            assert!(tail_at_least(r, n, q) >= c - 1e-12, "{n} {q}: r {r}");
            assert!(
                tail_at_least(r + 1, n, q) < c,
                "{n} {q}: r {r} not the largest"
            );
        } else {
            assert!(tail_at_least(1, n, q) < c);
        }
        let s = upper_rank(n, q, c).unwrap();
        assert!(1.0 - tail_at_least(s, n, q) >= c - 1e-12, "{n} {q}: s {s}");
        assert!(
            1.0 - tail_at_least(s - 1, n, q) < c,
            "{n} {q}: s {s} not the smallest"
        );
    }
    // A median interval for n = 20 at 95 % a side: ranks 6 and 15 (P(Bin(20, ½) ≤ 5) =
    // 0.0207 ≤ 0.05 < P(≤ 6) = 0.0577, the classic sign-test table value).
    assert_eq!(lower_rank(20, 0.5, 0.95), Some(6));
    assert_eq!(upper_rank(20, 0.5, 0.95), Some(15));
    // Too few runs for a 99.865 % upper bound at 97.5 %: 1 − qⁿ ≥ 0.975 needs n ≥ 2731.
    assert_eq!(runs_for_bound(0.998_65, 0.975), 2731);
    assert_eq!(upper_rank(2730, 0.998_65, 0.975), None);
    assert_eq!(upper_rank(2731, 0.998_65, 0.975), Some(2731));
    // The distribution names the runs of the extremes, says "no bound" at small N.
    let v: Vec<(u64, f64)> = (0..100)
        .map(|i| (i + 10, ((i * 37) % 100) as f64))
        .collect();
    let d = distribution(&v, 0.95).unwrap();
    assert_eq!((d.min_run, d.max_run), (10, 10 + 27)); // 37·27 = 999 ≡ 99 (mod 100)
    assert!(d.percentiles[4].upper.is_none() && d.percentiles[2].upper.is_some());
}

/// The Ishigami function (Ishigami & Homma 1990), a = 7, b = 0.1.
fn ishigami(x: &[f64]) -> f64 {
    x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
}

#[test]
fn sobol_indices_of_ishigami_match_the_analytic_values() {
    // Oracle: analytic indices for x ~ U(−π, π)³ (Sobol & Levitan 1999; Saltelli et al. 2008,
    // *Global Sensitivity Analysis: The Primer*, Wiley): with a = 7, b = 0.1,
    // V = a²/8 + bπ⁴/5 + b²π⁸/18 + 1/2, V₁ = (1 + bπ⁴/5)²/2, V₂ = a²/8, V₁₃ = 8b²π⁸/225.
    let (a, b) = (7.0f64, 0.1f64);
    let pi = std::f64::consts::PI;
    let v = a * a / 8.0 + b * pi.powi(4) / 5.0 + b * b * pi.powi(8) / 18.0 + 0.5;
    let v1 = 0.5 * (1.0 + b * pi.powi(4) / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = 8.0 * b * b * pi.powi(8) / 225.0;
    let first = [v1 / v, v2 / v, 0.0];
    let total = [(v1 + v13) / v, v2 / v, v13 / v];
    let n = 1 << 14;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut draw = || -> Vec<f64> { (0..3).map(|_| rng.random_range(-pi..pi)).collect() };
    let am: Vec<Vec<f64>> = (0..n).map(|_| draw()).collect();
    let bm: Vec<Vec<f64>> = (0..n).map(|_| draw()).collect();
    let fa: Vec<f64> = am.iter().map(|x| ishigami(x)).collect();
    let fb: Vec<f64> = bm.iter().map(|x| ishigami(x)).collect();
    let fab: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let mut x = am[j].clone();
                    x[i] = bm[j][i];
                    ishigami(&x)
                })
                .collect()
        })
        .collect();
    let names: Vec<String> = ["x1", "x2", "x3"].map(String::from).to_vec();
    let s = sobol_indices(&names, &fa, &fb, &fab, 0.95, 1).unwrap();
    // Tolerance: the estimators' standard errors at N = 2¹⁴ are ≈ 0.01 (the bootstrap
    // intervals below say so); 0.03 is three of them.
    for (i, name) in names.iter().enumerate() {
        let x = &s.inputs[name];
        eprintln!(
            "{name}: S {:.4} (analytic {:.4}), ST {:.4} (analytic {:.4})",
            x.first_order, first[i], x.total, total[i]
        );
        assert!((x.first_order - first[i]).abs() < 0.03, "{name} S {x:?}");
        assert!((x.total - total[i]).abs() < 0.03, "{name} ST {x:?}");
        assert!(
            x.first_order_interval[0] <= x.first_order
                && x.first_order <= x.first_order_interval[1]
        );
        assert!(x.total_interval[0] <= x.total && x.total <= x.total_interval[1]);
        assert!(
            x.total_interval[1] - x.total_interval[0] < 0.06,
            "{name} {x:?}"
        );
    }
    assert!((s.variance - v).abs() / v < 0.05, "{} vs {v}", s.variance);
}

#[test]
fn src_of_a_linear_model_are_its_scaled_coefficients() {
    // Oracle: y = 3 x₁ − 2 x₂ + 0.5 x₃ + ε, xᵢ ~ N(0, σᵢ), σ = (1, 2, 4), ε ~ N(0, 5):
    // Var y = 9 + 16 + 4 + 25 = 54, SRCᵢ = bᵢσᵢ/√54, R² = 29/54. Sampling error at n = 2·10⁴
    // is ≈ 1/√n = 0.007; tolerance 0.02.
    let n = 20_000;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let sig = [1.0, 2.0, 4.0];
    let coef = [3.0, -2.0, 0.5];
    let mut x: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(n)).collect();
    let mut y = Vec::with_capacity(n);
    for _ in 0..n {
        let mut s = 0.0;
        for i in 0..3 {
            let v: f64 = rng.sample::<f64, _>(StandardNormal) * sig[i];
            x[i].push(v);
            s += coef[i] * v;
        }
        y.push(s + 5.0 * rng.sample::<f64, _>(StandardNormal));
    }
    let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
    let r = sensitivity(&names, &x, &y);
    for i in 0..3 {
        let want = coef[i] * sig[i] / 54f64.sqrt();
        let got = r.inputs[&names[i]].src.unwrap();
        eprintln!("SRC {i}: {got:.4} vs {want:.4}");
        assert!((got - want).abs() < 0.02, "{i}: {got} vs {want}");
    }
    assert!((r.r_squared.unwrap() - 29.0 / 54.0).abs() < 0.02);
    // Oracle: a strictly increasing function has Spearman correlation 1 exactly.
    let e: Vec<f64> = x[0].iter().map(|v| v.exp()).collect();
    assert!((spearman(&x[0], &e).unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn ellipse_axes_of_a_sampled_bivariate_normal() {
    // Oracle: points drawn from a bivariate normal in the local (east, north) plane with
    // σ_major = 10 km along 30° from north and σ_minor = 3 km: the 1σ semi-axes are the σs,
    // the 99 % ellipse's are √(−2 ln 0.01) = 3.035 times them. Sampling error of a σ at
    // n = 4·10⁴ is σ/√(2n) = 0.35 %; tolerance 1.5 %, 1° on the orientation.
    let (lat0, lon0) = ((-2.0f64).to_radians(), (-44.0f64).to_radians());
    let psi = 30f64.to_radians();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let pts: Vec<(u64, f64, f64)> = (0..40_000u64)
        .map(|i| {
            let a: f64 = rng.sample::<f64, _>(StandardNormal) * 10e3;
            let b: f64 = rng.sample::<f64, _>(StandardNormal) * 3e3;
            let (e, n) = (a * psi.sin() + b * psi.cos(), a * psi.cos() - b * psi.sin());
            let (la, lo) = from_local_en(lat0, lon0, e, n);
            (i, la, lo)
        })
        .collect();
    let el = impact_ellipse("payload", &pts, lat0, lon0).unwrap();
    let one = &el.ellipses[0];
    eprintln!("1σ ellipse {one:?}");
    assert!((one.semi_major_km - 10.0).abs() < 0.15, "{one:?}");
    assert!((one.semi_minor_km - 3.0).abs() < 0.045, "{one:?}");
    assert!(
        (one.orientation_deg_from_north - 30.0).abs() < 1.0,
        "{one:?}"
    );
    let k99 = (-2.0 * 0.01f64.ln()).sqrt();
    let p99 = &el.ellipses[2];
    assert!((p99.semi_major_km / (10.0 * k99) - 1.0).abs() < 0.015);
    assert!((p99.area_km2 / (std::f64::consts::PI * 30.0 * k99 * k99) - 1.0).abs() < 0.03);
    // Share inside: binomial sampling error ≈ √(0.95·0.05/n) = 0.1 %.
    assert!((el.ellipses[1].fraction_of_runs_inside - 0.95).abs() < 0.005);
    assert!(el.mean_range_km < 0.5, "{}", el.mean_range_km);
}

fn footprint() -> vsb::output::geo::Footprint {
    let (lat0, lon0) = ((-2.0f64).to_radians(), (-44.0f64).to_radians());
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let pts: Vec<(u64, f64, f64)> = (0..50u64)
        .map(|i| {
            let e: f64 = rng.sample::<f64, _>(StandardNormal) * 5e3;
            let n: f64 = rng.sample::<f64, _>(StandardNormal) * 2e3;
            let (la, lo) = from_local_en(lat0, lon0, e + 1e5, n);
            (i, la, lo)
        })
        .collect();
    vsb::output::geo::Footprint {
        title: "test <&> footprint".into(),
        site_deg: (-44.0, -2.0),
        track_deg: vec![(-44.0, -2.0), (-43.5, -1.9), (-43.1, -1.95)],
        impacts: pts
            .iter()
            .map(|p| {
                (
                    "payload".to_string(),
                    p.0,
                    p.2.to_degrees(),
                    p.1.to_degrees(),
                )
            })
            .collect(),
        ellipses: vec![impact_ellipse("payload", &pts, lat0, lon0).unwrap()],
    }
}

#[test]
fn geojson_parses_back_as_a_feature_collection() {
    let f = footprint();
    let v: serde_json::Value = serde_json::from_str(&vsb::output::geo::geojson(&f)).unwrap();
    assert_eq!(v["type"], "FeatureCollection");
    let feats = v["features"].as_array().unwrap();
    let kind = |k: &str| {
        feats
            .iter()
            .filter(|x| x["properties"]["kind"] == k)
            .count()
    };
    assert_eq!(
        (kind("site"), kind("track"), kind("ellipse"), kind("impact")),
        (1, 1, 3, 50)
    );
    for x in feats {
        assert_eq!(x["type"], "Feature");
        if x["geometry"]["type"] == "Polygon" {
            // RFC 7946 §3.1.6: a linear ring is closed and has ≥ 4 positions.
            let ring = x["geometry"]["coordinates"][0].as_array().unwrap();
            assert!(ring.len() >= 4 && ring.first() == ring.last());
            // … and an exterior ring runs anticlockwise: positive shoelace area.
            let area2: f64 = ring
                .windows(2)
                .map(|w| {
                    let (a, b) = (&w[0], &w[1]);
                    a[0].as_f64().unwrap() * b[1].as_f64().unwrap()
                        - b[0].as_f64().unwrap() * a[1].as_f64().unwrap()
                })
                .sum();
            assert!(area2 > 0.0, "ring runs clockwise");
            for p in ring {
                let (lon, lat) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                assert!(
                    (-43.3..-42.9).contains(&lon) && (-2.1..-1.9).contains(&lat),
                    "{p}"
                );
            }
        }
    }
}

#[test]
fn kml_parses_back_with_every_placemark() {
    let f = footprint();
    let text = vsb::output::geo::kml(&f);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "kml");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.opengis.net/kml/2.2")
    );
    let marks = doc
        .descendants()
        .filter(|n| n.has_tag_name("Placemark"))
        .count();
    assert_eq!(marks, 1 + 1 + 3 + 50);
    for c in doc.descendants().filter(|n| n.has_tag_name("coordinates")) {
        for t in c.text().unwrap().split_whitespace() {
            let v: Vec<f64> = t.split(',').map(|x| x.parse().unwrap()).collect();
            assert_eq!(v.len(), 3);
        }
    }
    assert!(doc
        .descendants()
        .any(|n| n.text() == Some("test <&> footprint")));
}

fn mission(name: &str) -> Mission {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("missions")
        .join(name);
    Mission::parse(&std::fs::read_to_string(&p).unwrap(), Some(&p)).unwrap()
}

#[test]
fn sobol_study_and_impacts_are_the_same_at_1_and_2_threads() {
    let m = mission("vsb30.toml");
    let o = RunOptions::for_mission(&m, false).unwrap();
    assert!(
        o.impacts && o.fly_to_impact,
        "vsb30 is suborbital: impacts automatic"
    );
    let go = |threads| {
        let b = Batch {
            runs: 12,
            seed: 9,
            threads,
            guided: false,
        };
        let stop = AtomicBool::new(false);
        let recs = run_batch_with(&m, &b, &o, &|| {}, &stop).unwrap();
        let s = vsb::mc::sobol::sobol_study(&m, &recs, 9, threads, false, &o, 0.95, &|| {}, &stop)
            .unwrap();
        let sum = vsb::mc::batch::summarize_batch_with(&m, &b, &recs, 150.0, 0.9);
        (
            serde_json::to_string(&s).unwrap(),
            serde_json::to_string(&sum.impact_ellipses).unwrap(),
            serde_json::to_string(&sum.sensitivity).unwrap(),
        )
    };
    let (a, b) = (go(1), go(2));
    assert_eq!(a, b);
    assert!(a.0.contains("payload_impact_range_km") && a.1.contains("stage 2"));
}

#[test]
fn cli_footprint_study_writes_parseable_maps_and_refuses_bad_sobol() {
    // Oracle: the JSON contract (issue 12 §4) and the file formats (parsed back); a Sobol
    // study that cannot be made is refused with exit 2 before anything is written.
    let d = tempfile::tempdir().unwrap();
    let (g, k) = (d.path().join("f.geojson"), d.path().join("f.kml"));
    let root = env!("CARGO_MANIFEST_DIR");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vsb"))
        .args([
            "montecarlo",
            "missions/vsb30.toml",
            "-n",
            "30",
            "--json",
            "--confidence",
            "0.9",
        ])
        .arg("--geojson")
        .arg(&g)
        .arg("--kml")
        .arg(&k)
        .current_dir(root)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["orbit_probability"]["confidence"], 0.9);
    let objects: Vec<&str> = j["impact_ellipses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["object"].as_str().unwrap())
        .collect();
    assert_eq!(objects, ["payload", "stage 1", "stage 2"]);
    let gj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&g).unwrap()).unwrap();
    assert_eq!(gj["type"], "FeatureCollection");
    let kml = std::fs::read_to_string(&k).unwrap();
    roxmltree::Document::parse(&kml).unwrap();
    let bad = d.path().join("bad.geojson");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vsb"))
        .args(["montecarlo", "--sobol", "-n", "2", "--geojson"])
        .arg(&bad)
        .current_dir(root)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--sobol needs at least 3 rows"));
    assert!(!bad.exists());
}

#[test]
fn normal_quantile_and_incomplete_beta_against_closed_forms() {
    // Oracle: tabulated normal quantiles (Abramowitz & Stegun table 26.5): z(0.975) =
    // 1.959963985, z(0.95) = 1.644853627, z(0.99865) = 3.000 (Φ(3) = 0.998650102); the
    // approximation is good to 1.15e-9 relative.
    use vsb::mc::stats::binomial::{incomplete_beta, normal_quantile};
    assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 5e-9);
    assert!((normal_quantile(0.95) - 1.644_853_627).abs() < 5e-9);
    assert!((normal_quantile(0.025) + 1.959_963_985).abs() < 5e-9);
    assert!((normal_quantile(0.998_650_102) - 3.0).abs() < 1e-6);
    // Oracle: I_x(1, b) = 1 − (1 − x)^b and I_x(a, 1) = x^a.
    for &(x, p) in &[(0.1, 3.0), (0.5, 10.0), (0.97, 0.5), (0.3, 200.0)] {
        assert!((incomplete_beta(1.0, p, x) - (1.0 - (1.0 - x).powf(p))).abs() < 1e-13);
        assert!((incomplete_beta(p, 1.0, x) - x.powf(p)).abs() < 1e-13);
    }
}

#[test]
fn value_only_statistics_equal_those_of_sorted_run_value_pairs() {
    // Oracle: the definition, computed independently here — sort the (run, value) pairs by
    // (value, run): the first pair names the minimum's run, the first pair with the largest
    // value the maximum's run, and the order statistics are the sorted values. The library
    // keeps only the values (8 B a run, not 16) and finds the runs in a separate pass; it must
    // agree to the bit, with ties at both extremes, NaN and infinities left out, and the
    // pairs given out of run order.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut v: Vec<(u64, f64)> = (0..5000u64)
        .map(|i| {
            let x: f64 = rng.sample(StandardNormal);
            // Rounded to 1/8 so that values repeat (ties), extremes included.
            (i * 7 + 3, (x * 8.0).round() / 8.0)
        })
        .collect();
    let lo = v.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = v.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    v.push((1, lo)); // a second, earlier run at the minimum
    v.push((2, hi)); // and at the maximum
    v.push((0, f64::NAN));
    v.push((5, f64::INFINITY));
    v.reverse();
    let mut pairs: Vec<(u64, f64)> = v.iter().copied().filter(|p| p.1.is_finite()).collect();
    pairs.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    let xs: Vec<f64> = pairs.iter().map(|p| p.1).collect();
    let d = distribution(&v, 0.9).unwrap();
    assert_eq!(d.runs, xs.len() as u64);
    assert_eq!((d.min_run, d.max_run), (1, 2));
    assert_eq!(pairs[0].0, 1);
    for b in &d.percentiles {
        let q = b.percent / 100.0;
        let h = (xs.len() - 1) as f64 * q;
        let (i, f) = (h.floor() as usize, h - h.floor());
        let est = xs[i] + f * (xs[(i + 1).min(xs.len() - 1)] - xs[i]);
        assert_eq!(b.estimate.to_bits(), est.to_bits(), "{}", b.percent);
        let side = 0.5 * (1.0 + 0.9);
        let r = lower_rank(xs.len() as u64, q, side).unwrap();
        let s = upper_rank(xs.len() as u64, q, side).unwrap();
        assert_eq!(b.lower, Some(xs[r as usize - 1]));
        assert_eq!(b.upper, Some(xs[s as usize - 1]));
    }
}
