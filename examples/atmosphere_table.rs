//! Prints the comparison tables of `docs/atmosphere.md`: the thesis model against USSA-76 below
//! 86 km, the thesis model alone above, and the state on both sides of every thesis layer base.
//!
//! Run with `cargo run --example atmosphere_table`.

use vsb::models::atmosphere::{AtmState, AtmosphereModel};

/// Altitudes of the side-by-side table, km.
const LOW_KM: [f64; 9] = [0.0, 5.0, 11.0, 20.0, 32.0, 47.0, 51.0, 71.0, 86.0];

/// Altitudes of the thesis-only table, km, with the density of USSA-76 Table I where the
/// standard tabulates it (published values, kg/m³; its 86–1000 km part is not implemented).
const HIGH_KM: [(f64, Option<f64>); 8] = [
    (100.0, Some(5.604e-7)),
    (150.0, Some(2.076e-9)),
    (200.0, Some(2.541e-10)),
    (300.0, Some(1.916e-11)),
    (500.0, Some(5.215e-13)),
    (700.0, None),
    (1000.0, Some(3.561e-15)),
    (2000.0, None),
];

/// Base altitudes h_i of thesis tables 4.9–4.12, km.
const THESIS_BASES_KM: [f64; 20] = [
    11.0191, 20.0631, 32.1619, 47.3501, 51.4125, 71.8020, 86.0, 100.0, 110.0, 120.0, 150.0, 160.0,
    170.0, 190.0, 230.0, 300.0, 400.0, 500.0, 600.0, 700.0,
];

/// The largest f64 below a positive `x`.
fn just_below(x: f64) -> f64 {
    f64::from_bits(x.to_bits() - 1)
}

fn main() {
    let thesis = AtmosphereModel::thesis();
    let ussa = AtmosphereModel::ussa76();

    println!("| h (km) | T thesis (K) | T USSA-76 (K) | p thesis (Pa) | p USSA-76 (Pa) | ρ thesis (kg/m³) | ρ USSA-76 (kg/m³) | Δρ/ρ_USSA |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for h_km in LOW_KM {
        // At 86 km the USSA-76 model hands over to the thesis layers: show the standard's side.
        let (label, h_ussa_m) = if h_km >= 86.0 {
            ("86⁻".to_string(), just_below(h_km * 1e3))
        } else {
            (format!("{h_km}"), h_km * 1e3)
        };
        let (a, b) = (thesis.at(h_km * 1e3), ussa.at(h_ussa_m));
        println!(
            "| {label} | {:.3} | {:.3} | {:.5e} | {:.5e} | {:.5e} | {:.5e} | {:+.2} % |",
            a.temperature_k,
            b.temperature_k,
            a.pressure_pa,
            b.pressure_pa,
            a.density_kg_m3,
            b.density_kg_m3,
            100.0 * (a.density_kg_m3 / b.density_kg_m3 - 1.0),
        );
    }

    println!();
    println!("| h (km) | T thesis (K) | p thesis (Pa) | ρ thesis (kg/m³) | a_s (m/s) | M (kg/mol) | ρ USSA-76 Table I (kg/m³) | ρ thesis / ρ Table I |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (h_km, published) in HIGH_KM {
        let a = thesis.at(h_km * 1e3);
        let (pub_text, ratio_text) = match published {
            Some(rho) => (
                format!("{rho:.3e}"),
                format!("{:.2}", a.density_kg_m3 / rho),
            ),
            None => ("—".to_string(), "—".to_string()),
        };
        println!(
            "| {h_km} | {:.1} | {:.4e} | {:.4e} | {:.1} | {:.5} | {pub_text} | {ratio_text} |",
            a.temperature_k,
            a.pressure_pa,
            a.density_kg_m3,
            a.speed_of_sound_m_s,
            a.molar_mass_kg_mol,
        );
    }

    println!();
    println!("| h_i (km) | T below (K) | T_i (K) | p_i (Pa) | ρ⁺/ρ⁻ − 1 |");
    println!("|---:|---:|---:|---:|---:|");
    for h_km in THESIS_BASES_KM {
        let h_m = h_km * 1e3;
        let (below, at): (AtmState, AtmState) = (thesis.at(just_below(h_m)), thesis.at(h_m));
        println!(
            "| {h_km} | {:.3} | {:.3} | {:.6e} | {:+.3} % |",
            below.temperature_k,
            at.temperature_k,
            at.pressure_pa,
            100.0 * (at.density_kg_m3 / below.density_kg_m3 - 1.0),
        );
    }

    let (below, at) = (ussa.at(just_below(86e3)), ussa.at(86e3));
    println!();
    println!(
        "USSA-76 → thesis hand-over at 86 km: ρ {:.5e} → {:.5e} kg/m³ ({:+.2} %), p {:.5e} → {:.5e} Pa ({:+.2} %), T {:.3} → {:.3} K",
        below.density_kg_m3,
        at.density_kg_m3,
        100.0 * (at.density_kg_m3 / below.density_kg_m3 - 1.0),
        below.pressure_pa,
        at.pressure_pa,
        100.0 * (at.pressure_pa / below.pressure_pa - 1.0),
        below.temperature_k,
        at.temperature_k,
    );
}
