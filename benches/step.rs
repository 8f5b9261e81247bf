//! `cargo bench`: the decision step on each backend, on a small dense12 batch (256 instances,
//! one trial of 300 decisions). The GPU rows run when an adapter exists.

use amnav::{Batch, Cpu, Engine, Gpu, Params, RunOptions, World};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn batch(instances: u32) -> Batch {
    let params = Params {
        trials: 1,
        max_decisions: 300,
        ..Params::default()
    };
    Batch::seeds(
        World::shipped("dense12").expect("dense12 ships"),
        params,
        0..instances,
    )
}

fn decision_step(c: &mut Criterion) {
    let compiled = batch(256).compile().expect("the batch compiles");
    let options = RunOptions::default();
    let run = |engine: &dyn Engine| engine.run(&compiled, &options).expect("the batch runs");
    let decisions = run(&Cpu).decisions;
    let mut group = c.benchmark_group("decision step, dense12");
    group.throughput(Throughput::Elements(decisions));
    group.sample_size(10);
    group.bench_function("cpu", |b| b.iter(|| run(&Cpu)));
    match Gpu::open_api(amnav::GpuApi::Auto) {
        Ok(Some(gpu)) => {
            // Build the pipeline once, outside the measurement.
            run(&gpu);
            group.bench_function(format!("gpu ({})", gpu.info.name), |b| b.iter(|| run(&gpu)));
        }
        _ => eprintln!("no GPU adapter: the GPU row is skipped"),
    }
    group.finish();
}

criterion_group!(benches, decision_step);
criterion_main!(benches);
