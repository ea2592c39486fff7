//! Benchmark: a 1 000-run Monte Carlo batch of the dispersed VSB-30-3, each run to its last
//! burnout, on 1 and 2 worker threads: collected into a `Vec` (`run_batch`), and streamed as
//! `vsb montecarlo --csv` streams it (`run_stream` into the summary accumulator and the
//! per-run CSV, written to `io::sink`); and a 100-run guided batch (`vsb montecarlo --guided`)
//! on 1 and 2 threads.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use vsb::mc::batch::{run_batch, run_stream, Batch, BatchAccumulator};
use vsb::mc::records::{Precision, RunsCsv};
use vsb::Mission;

fn batch(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/vsb30-3.toml");
    let mission = Mission::load(&path).expect("mission");
    let cancel = AtomicBool::new(false);
    let mut g = c.benchmark_group("montecarlo 1000 runs");
    g.sample_size(10);
    g.throughput(Throughput::Elements(1000));
    for threads in [1usize, 2] {
        let spec = Batch {
            runs: 1000,
            seed: 1,
            threads,
            guided: false,
        };
        g.bench_function(format!("{threads} thread(s)"), |b| {
            b.iter(|| black_box(run_batch(&mission, &spec, &|| {}, &cancel).unwrap()))
        });
        g.bench_function(format!("{threads} thread(s), streamed with CSV"), |b| {
            b.iter(|| {
                let mut acc = BatchAccumulator::new(150.0);
                let mut csv =
                    RunsCsv::new(std::io::sink(), &mission, 150.0, Precision::Report).unwrap();
                run_stream(&mission, &spec, 0..1000, &|| {}, &cancel, &mut |r| {
                    acc.push(&r);
                    csv.row(&r)
                })
                .unwrap();
                black_box(acc.summary(&mission, &spec))
            })
        });
    }
    g.finish();
    // Guided: each run re-solves its last stage's ignition delay (a root solve of whole
    // flights) before it flies.
    let mut g = c.benchmark_group("montecarlo guided 100 runs");
    g.sample_size(10);
    g.throughput(Throughput::Elements(100));
    for threads in [1usize, 2] {
        let spec = Batch {
            runs: 100,
            seed: 1,
            threads,
            guided: true,
        };
        g.bench_function(format!("{threads} thread(s)"), |b| {
            b.iter(|| black_box(run_batch(&mission, &spec, &|| {}, &cancel).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, batch);
criterion_main!(benches);
