// The heat map: the end point of every applied move counted in a grid of pixels over the
// arena, one panel per trial; the contact sheet: the last trial's moves of the first seeds,
// a tile each; and the swarm: the first seeds' positions every few decisions. Twin of
// crates/kernel/src/cpu/heat.rs. Integer atomics commute, so the counts are the same
// whatever order the invocations run in.

fn heat_splat(trial: u32, x: i32, y: i32) {
    if (trial < dispatch.stride) {
        let w = dispatch.heat_width;
        let h = dispatch.heat_height;
        let px = min(umul_wide(u32(x), dispatch.heat_sx).y, w - 1u);
        let py = min(umul_wide(u32(y), dispatch.heat_sy).y, h - 1u);
        atomicAdd(&heat[(trial * h + (h - 1u - py)) * w + px], 1u);
    }
    let tile = INST.seed - dispatch.contact_first_seed;
    if (trial + 1u == P.trials && tile < dispatch.contact_count) {
        let tw = dispatch.contact_tile_width;
        let th = dispatch.contact_tile_height;
        let px = min(umul_wide(u32(x), dispatch.contact_sx).y, tw - 1u);
        let py = min(umul_wide(u32(y), dispatch.contact_sy).y, th - 1u);
        let row = (tile / dispatch.contact_columns) * th + (th - 1u - py);
        let col = (tile % dispatch.contact_columns) * tw + px;
        atomicAdd(&heat[dispatch.contact_offset + row * dispatch.contact_columns * tw + col], 1u);
    }
}

// Samples the first seeds every dispatch.swarm_every decisions: the position as the decision
// starts and the trial's punishments so far, and 1 to mark the sample written. Each sample has
// one writer, so the stores need no order.
fn swarm_sample(trial: u32, decision: u32, x: i32, y: i32) {
    let k = INST.seed - dispatch.swarm_first_seed;
    if (k >= dispatch.swarm_count || decision % dispatch.swarm_every != 0u) {
        return;
    }
    let frame = decision / dispatch.swarm_every;
    if (frame >= dispatch.swarm_frames || trial >= dispatch.stride) {
        return;
    }
    let at = dispatch.swarm_offset + ((k * dispatch.stride + trial) * dispatch.swarm_frames + frame) * 4u;
    let c = S.counts;
    atomicStore(&heat[at], u32(x));
    atomicStore(&heat[at + 1u], u32(y));
    atomicStore(&heat[at + 2u], c.obstacle_punishments + c.target_punishments + c.stall_punishments);
    atomicStore(&heat[at + 3u], 1u);
}
