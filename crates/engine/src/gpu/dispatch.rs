//! Stepping one chunk: the `init` entry point once for a fresh start, then `advance` until the
//! status buffer counts no unfinished instance. Each dispatch advances every unfinished
//! instance by at most the plan's steps, which keeps every invocation under lavapipe's loop cap.

use super::buffers::Chunk;
use super::{Gpu, Pipelines};
use crate::batch::RunOptions;
use crate::error::Result;
use crate::layout::Status;
use crate::progress::Progress;
use bytemuck::Zeroable;

impl Gpu {
    /// Records one dispatch of `pipeline` over the chunk.
    pub(super) fn encode(
        &self,
        pipeline: &wgpu::ComputePipeline,
        chunk: &Chunk,
    ) -> wgpu::CommandEncoder {
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &chunk.bind_group, &[]);
            pass.dispatch_workgroups(chunk.workgroups, 1, 1);
        }
        encoder
    }

    /// One dispatch of `advance` over the chunk, its status zeroed first; with `count`, the
    /// instances still unfinished after it, read back through the status's staging buffer.
    /// A batch's stepping and a session's both dispatch through here.
    pub(super) fn advance_once(
        &self,
        pipelines: &Pipelines,
        chunk: &Chunk,
        count: bool,
    ) -> Result<Option<u32>> {
        self.queue
            .write_buffer(&chunk.status, 0, bytemuck::bytes_of(&Status::zeroed()));
        let mut encoder = self.encode(&pipelines.advance, chunk);
        if count {
            encoder.copy_buffer_to_buffer(&chunk.status, 0, &chunk.status_read, 0, 16);
        }
        self.queue.submit([encoder.finish()]);
        if !count {
            return Ok(None);
        }
        let status: Status = bytemuck::pod_read_unaligned(&self.map(&chunk.status_read, 16)?);
        Ok(Some(status.unfinished))
    }
}

/// Steps every instance of the chunk to the end of its last trial; the dispatches it took.
pub(super) fn step_to_end(
    gpu: &Gpu,
    pipelines: &Pipelines,
    chunk: &Chunk,
    fresh: bool,
    options: &RunOptions,
    progress: &Progress,
) -> Result<usize> {
    if fresh {
        let encoder = gpu.encode(&pipelines.init, chunk);
        gpu.queue.submit([encoder.finish()]);
    }
    let mut dispatches = 0;
    let mut done_before = 0usize;
    loop {
        let unfinished = gpu.advance_once(pipelines, chunk, true)?.unwrap_or(0);
        dispatches += 1;
        let done = chunk.count - unfinished as usize;
        progress.advance((done - done_before) as u64, 0);
        done_before = done;
        if unfinished == 0 {
            return Ok(dispatches);
        }
        if options.stopped() {
            return Err(crate::error::Error::Interrupted);
        }
    }
}
