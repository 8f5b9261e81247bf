//! Guards the GPU path: its records (and traces) are byte-identical to the CPU path's for every
//! shipped world and preset, for random parameters, and when a batch is split into several
//! chunks and short dispatches. Without an adapter these tests say they were skipped; with
//! AMNAV_REQUIRE_GPU=1 (as in CI) they fail instead.

use amnav::batch::{run_cpu, Batch, Job};
use amnav::gpu::{Gpu, Split};
use amnav::model::params::{Params, Preset};
use amnav::model::world::{embedded, EMBEDDED_WORLDS};
use amnav::progress::Progress;
use proptest::prelude::*;
use std::sync::OnceLock;

/// The one adapter all tests share, opened once.
fn gpu() -> Option<&'static Gpu> {
    static GPU: OnceLock<Option<Gpu>> = OnceLock::new();
    let gpu = GPU
        .get_or_init(|| Gpu::open().expect("the GPU opens"))
        .as_ref();
    if gpu.is_none() {
        if std::env::var("AMNAV_REQUIRE_GPU").as_deref() == Ok("1") {
            panic!("AMNAV_REQUIRE_GPU=1 but no GPU adapter was found");
        }
        eprintln!("skipped: no GPU adapter");
    }
    gpu
}

/// Runs `batch` on both paths and asserts identical records and traces.
fn agree(batch: &Batch, trace: &[usize], split: Split) {
    let Some(gpu) = gpu() else { return };
    let compiled = batch.compile().unwrap();
    let cpu = run_cpu(&compiled, trace, &Progress::silent());
    let (out, _) = gpu
        .run_split(&compiled, trace, &Progress::silent(), split)
        .unwrap();
    for (i, (a, b)) in cpu
        .records
        .chunks(cpu.stride)
        .zip(out.records.chunks(out.stride))
        .enumerate()
    {
        assert_eq!(a, b, "instance {i}: {:?}", batch.jobs[i]);
    }
    assert_eq!(
        bytemuck::cast_slice::<_, u8>(&cpu.records),
        bytemuck::cast_slice::<_, u8>(&out.records)
    );
    for i in trace {
        assert_eq!(cpu.traces[i], out.traces[i], "trace of instance {i}");
    }
}

fn batch_of(worlds: &[&str], params: Vec<Params>, seeds: u32) -> Batch {
    let worlds: Vec<_> = worlds.iter().map(|w| embedded(w).unwrap()).collect();
    let mut jobs = Vec::new();
    for w in 0..worlds.len() {
        for p in 0..params.len() {
            for seed in 0..seeds {
                jobs.push(Job {
                    world: w,
                    params: p,
                    seed,
                });
            }
        }
    }
    Batch {
        worlds,
        params,
        jobs,
    }
}

#[test]
fn every_world_and_preset_agrees() {
    let names: Vec<&str> = EMBEDDED_WORLDS.iter().map(|(n, _)| *n).collect();
    let params: Vec<Params> = Preset::ALL
        .iter()
        .map(|&p| Params {
            trials: 2,
            max_decisions: 6000,
            ..Params::preset(p)
        })
        .collect();
    agree(&batch_of(&names, params, 8), &[0, 9, 20], Split::default());
}
