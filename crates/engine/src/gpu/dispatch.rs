//! One dispatch over a chunk: the encoding every stepper's dispatch shares, and `advance` with
//! its status counted. Each dispatch advances every unfinished instance by at most the
//! stepper's steps, which keeps every invocation under lavapipe's loop cap
//! ([`super::stepper`] loops them).

use super::buffers::Chunk;
use super::{Gpu, Pipelines};
use crate::error::Result;
use amnav_kernel::layout::Status;
use bytemuck::Zeroable;

/// What a dispatch of `advance` copies out for the host, in its own submission.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Readout {
    /// Nothing: the host reads nothing of this dispatch.
    Nothing,
    /// The status, to count the instances still unfinished.
    Unfinished,
    /// A session's sights, their first `bytes`, into their staging buffer.
    Sights(u64),
}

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

    /// One dispatch of `advance` over the chunk, and in the same submission the copy `readout`
    /// asks for; with [`Readout::Unfinished`], the instances still unfinished after it, read
    /// back through the status's staging buffer. A batch's stepping and a session's both
    /// dispatch through here.
    pub(super) fn advance_once(
        &self,
        pipelines: &Pipelines,
        chunk: &Chunk,
        readout: Readout,
    ) -> Result<Option<u32>> {
        if readout == Readout::Unfinished {
            // Only a count that is read needs to start from 0.
            self.queue
                .write_buffer(&chunk.status, 0, bytemuck::bytes_of(&Status::zeroed()));
        }
        let mut encoder = self.encode(&pipelines.advance, chunk);
        match readout {
            Readout::Nothing => {}
            Readout::Unfinished => {
                encoder.copy_buffer_to_buffer(&chunk.status, 0, &chunk.status_read, 0, 16)
            }
            Readout::Sights(bytes) => {
                let (sights, read) = (&chunk.agent.sights, &chunk.agent.sights_read);
                encoder.copy_buffer_to_buffer(sights, 0, read, 0, bytes)
            }
        }
        self.queue.submit([encoder.finish()]);
        if readout != Readout::Unfinished {
            return Ok(None);
        }
        let status: Status = bytemuck::pod_read_unaligned(&self.map(&chunk.status_read, 16)?);
        Ok(Some(status.unfinished))
    }
}
