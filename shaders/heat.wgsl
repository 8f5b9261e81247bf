// The heat map: the end point of every applied move counted in a grid of pixels over the
// arena, one panel per trial; and the contact sheet: the last trial's moves of the first seeds,
// a tile each. Twin of src/cpu/heat.rs. Integer atomics commute, so the counts are the same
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
