//! Reading results home: each chunk's records (and final states and traces, when asked for)
//! are copied back and scattered to their instances' places in the batch; the heat map once,
//! after the last chunk.

use super::buffers::{Chunk, Shared};
use super::plan::{ChunkPlan, Plan};
use super::{gpu_err, Gpu};
use crate::batch::{Compiled, GpuStats, Outcome, RunOptions};
use crate::error::Result;
use crate::progress::Progress;
use amnav_kernel::layout::{State, TraceEntry, TrialRecord};
use bytemuck::Zeroable;
use std::collections::HashMap;

impl Gpu {
    /// Copies `size` bytes of `buffer` into a mappable one and reads them.
    pub(super) fn read_back(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let staging = self.zeroed(
            "read back",
            size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let mut encoder = self.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, size.max(16));
        self.queue.submit([encoder.finish()]);
        self.map(&staging, size)
    }

    /// Maps a staging buffer, waiting for the device, and copies out its first `size` bytes.
    pub(super) fn map(&self, staging: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let mut bytes = vec![0; size as usize];
        self.map_into(staging, &mut bytes)?;
        Ok(bytes)
    }

    /// Maps a staging buffer, waiting for the device, and copies its first bytes into `out`.
    pub(super) fn map_into(&self, staging: &wgpu::Buffer, out: &mut [u8]) -> Result<()> {
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| gpu_err("waiting for the device", e))?;
        rx.recv()
            .map_err(|e| gpu_err("reading back", e))?
            .map_err(|e| gpu_err("reading back", e))?;
        {
            let view = staging
                .get_mapped_range(..)
                .map_err(|e| gpu_err("reading back", e))?;
            out.copy_from_slice(&view[..out.len()]);
        }
        staging.unmap();
        Ok(())
    }
}

/// The run's results as the chunks come home.
pub(super) struct Results {
    stride: usize,
    records: Vec<TrialRecord>,
    states: Vec<State>,
    traces: HashMap<usize, Vec<TraceEntry>>,
    pub stats: GpuStats,
    /// Seconds spent stepping, over all chunks.
    pub seconds: f64,
}

impl Results {
    pub fn new(compiled: &Compiled, plan: &Plan, options: &RunOptions) -> Results {
        let n = compiled.instances.len();
        Results {
            stride: compiled.stride,
            records: vec![TrialRecord::default(); n * compiled.stride],
            states: if options.keep_states {
                vec![State::zeroed(); n]
            } else {
                Vec::new()
            },
            traces: HashMap::new(),
            stats: GpuStats {
                steps_per_dispatch: plan.steps,
                ..GpuStats::default()
            },
            seconds: 0.0,
        }
    }

    /// Reads a finished chunk back into the batch's order.
    pub fn take_chunk(
        &mut self,
        gpu: &Gpu,
        compiled: &Compiled,
        plan: &Plan,
        chunk: &ChunkPlan,
        buffers: &Chunk,
        progress: &Progress,
    ) -> Result<()> {
        let stride = compiled.stride;
        let members = &chunk.members;
        let record_bytes = (members.len() * stride * std::mem::size_of::<TrialRecord>()) as u64;
        let bytes = gpu.read_back(&buffers.records, record_bytes)?;
        let records: &[TrialRecord] = bytemuck::cast_slice(&bytes);
        for (k, &i) in members.iter().enumerate() {
            self.records[i * stride..(i + 1) * stride]
                .copy_from_slice(&records[k * stride..(k + 1) * stride]);
        }
        progress.advance(0, records.iter().map(|r| r.decisions as u64).sum());
        if !self.states.is_empty() {
            let state_bytes = (members.len() * std::mem::size_of::<State>()) as u64;
            let bytes = gpu.read_back(&buffers.states, state_bytes)?;
            let states: &[State] = bytemuck::cast_slice(&bytes);
            for (k, &i) in members.iter().enumerate() {
                self.states[i] = states[k];
            }
        }
        if !buffers.slots.is_empty() {
            let capacity = plan.trace_capacity;
            let entry = std::mem::size_of::<TraceEntry>() as u64;
            let bytes = gpu.read_back(
                &buffers.traces,
                buffers.slots.len() as u64 * capacity * entry,
            )?;
            let all: &[TraceEntry] = bytemuck::cast_slice(&bytes);
            for (slot, &i) in buffers.slots.iter().enumerate() {
                let p = &compiled.params[compiled.instances[i].params as usize];
                let base = slot * capacity as usize;
                let mut entries = Vec::new();
                for t in 0..p.trials as usize {
                    let from = base + t * p.max_decisions as usize;
                    let made = self.records[i * stride + t].decisions as usize;
                    entries.extend_from_slice(&all[from..from + made]);
                }
                self.traces.insert(i, entries);
            }
        }
        Ok(())
    }

    /// The outcome, with the heat map read back once every chunk has counted into it.
    pub fn finish(self, gpu: &Gpu, plan: &Plan, shared: &Shared) -> Result<Outcome> {
        let heat = if plan.heat.is_some() {
            let bytes = gpu.read_back(&shared.heat, shared.heat_cells as u64 * 4)?;
            bytemuck::pod_collect_to_vec::<u8, u32>(&bytes)
        } else {
            Vec::new()
        };
        let decisions = self.records.iter().map(|r| r.decisions as u64).sum();
        Ok(Outcome {
            stride: self.stride,
            records: self.records,
            traces: self.traces,
            states: self.states,
            decisions,
            seconds: self.seconds,
            heat,
            gpu: Some(self.stats),
        })
    }
}
