//! One dispatch over a chunk: the encoding every stepper's dispatch shares, and `advance` with
//! its status counted. Each dispatch advances every unfinished instance by at most the
//! stepper's steps, which keeps every invocation under lavapipe's loop cap
//! ([`super::stepper`] loops them).

use super::buffers::Chunk;
use super::{Gpu, Pipelines};
use crate::error::Result;
use amnav_kernel::layout::Status;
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
