//! `cargo bench`: the decision step on each backend, on a small dense12 batch (256 instances,
//! one trial of 300 decisions). The GPU rows run when an adapter exists.

use amnav::batch::{run_cpu, Batch};
use amnav::gpu::{Gpu, Split};
use amnav::model::params::Params;
use amnav::model::world::embedded;
use amnav::progress::Progress;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn batch(instances: u32) -> Batch {
    let params = Params {
        trials: 1,
        max_decisions: 300,
        ..Params::default()
    };
    Batch::seeds(
        embedded("dense12").expect("dense12 ships"),
        params,
        0..instances,
    )
}

fn decision_step(c: &mut Criterion) {
    let compiled = batch(256).compile().expect("the batch compiles");
    let decisions = run_cpu(&compiled, &[], &Progress::silent(), Split::default()).decisions;
    let mut group = c.benchmark_group("decision step, dense12");
    group.throughput(Throughput::Elements(decisions));
    group.sample_size(10);
    group.bench_function("cpu", |b| {
        b.iter(|| run_cpu(&compiled, &[], &Progress::silent(), Split::default()))
    });
    match Gpu::open() {
        Ok(Some(gpu)) => {
            // Build the pipeline once, outside the measurement.
            gpu.run(&compiled, &[], &Progress::silent())
                .expect("the GPU runs");
            group.bench_function(format!("gpu ({})", gpu.info.name), |b| {
                b.iter(|| {
                    gpu.run_split(&compiled, &[], &Progress::silent(), Split::default())
                        .expect("the GPU runs")
                })
            });
        }
        _ => eprintln!("no GPU adapter: the GPU row is skipped"),
    }
    group.finish();
}

criterion_group!(benches, decision_step);
criterion_main!(benches);
