// The heat map: the end point of every applied move counted in a grid of pixels over the
// arena, one panel per trial. Twin of src/cpu/heat.rs. Integer atomics commute, so the grid is
// the same whatever order the invocations run in.

fn heat_splat(trial: u32, x: i32, y: i32) {
    let w = dispatch.heat_width;
    let h = dispatch.heat_height;
    if (trial >= dispatch.stride) {
        return;
    }
    let px = min(umul_wide(u32(x), dispatch.heat_sx).y, w - 1u);
    let py = min(umul_wide(u32(y), dispatch.heat_sy).y, h - 1u);
    atomicAdd(&heat[(trial * h + (h - 1u - py)) * w + px], 1u);
}
