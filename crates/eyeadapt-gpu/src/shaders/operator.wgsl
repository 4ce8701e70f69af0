// The static operator's passes (Ledda et al. 2004, section 4), in the order the host records them:
// luminance (Eq. 6, 7) -> per plane: the bilateral grid (Eq. 8-10: splat, resolve, blur x, y, ln I, slice) or the
// exact filter -> response and display (Eq. 1-5, 11-13), with the SDR shoulder and sRGB encoding for 8-bit output.
// The grid's layout, taps and the choice between grid and exact filter are the model's (BilateralGrid::plan).

// Photopic Y (Eq. 6) and scotopic Y' (Eq. 7) of the scene, raised to LUMINANCE_FLOOR and lowered to
// MAX_SCENE_LUMINANCE (NaN becomes the floor), as local::luminance_planes; their least and greatest values go to
// `bounds` for the host's grid layout. Each invocation takes LUMINANCE_RUN pixels a workgroup apart (neighbouring
// invocations read neighbouring pixels) and keeps their bounds in registers; then one workgroup atomic per
// invocation and bound, and one global atomic per workgroup and bound (as bits: positive floats order as their bits).
var<workgroup> group_bounds: array<atomic<u32>, 4>;

fn bound(v: f32) -> f32 {
    // A comparison with NaN is false: NaN becomes the floor.
    return min(select(LUMINANCE_FLOOR, v, v > LUMINANCE_FLOOR), MAX_SCENE_LUMINANCE);
}

@compute @workgroup_size(WORKGROUP)
fn luminance(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    if local == 0u {
        atomicStore(&group_bounds[0], bitcast<u32>(MAX_SCENE_LUMINANCE));
        atomicStore(&group_bounds[1], 0u);
        atomicStore(&group_bounds[2], bitcast<u32>(MAX_SCENE_LUMINANCE));
        atomicStore(&group_bounds[3], 0u);
    }
    workgroupBarrier();
    let first = (group.y * groups.x + group.x) * WORKGROUP * LUMINANCE_RUN + local;
    // (least Y, greatest Y, least Y', greatest Y'), from the neutral bounds.
    var b = vec4<f32>(MAX_SCENE_LUMINANCE, 0.0, MAX_SCENE_LUMINANCE, 0.0);
    for (var k = 0u; k < LUMINANCE_RUN; k++) {
        let i = first + k * WORKGROUP;
        if i < frame.pixels {
            let rgb = scene_rgb(i);
            let y = bound(dot(PHOTOPIC_FROM_WORKING, rgb));
            let s = bound(scotopic(rgb));
            lum_y[i] = y;
            lum_s[i] = s;
            b = vec4<f32>(min(b.x, y), max(b.y, y), min(b.z, s), max(b.w, s));
        }
    }
    atomicMin(&group_bounds[0], bitcast<u32>(b.x));
    atomicMax(&group_bounds[1], bitcast<u32>(b.y));
    atomicMin(&group_bounds[2], bitcast<u32>(b.z));
    atomicMax(&group_bounds[3], bitcast<u32>(b.w));
    workgroupBarrier();
    if local == 0u {
        atomicMin(&bounds[0], atomicLoad(&group_bounds[0]));
        atomicMax(&bounds[1], atomicLoad(&group_bounds[1]));
        atomicMin(&bounds[2], atomicLoad(&group_bounds[2]));
        atomicMax(&bounds[3], atomicLoad(&group_bounds[3]));
    }
}

// A coordinate on a grid axis of `len` cells: the lower cell (at most len - 2, so the upper one exists) and the
// tent weight of the upper one, as the CPU grid's `cell`.
struct Place {
    i: u32,
    t: f32,
}

fn place(coord: f32, len: u32) -> Place {
    let c = max(coord, 0.0);
    let i = min(u32(c), len - 2u);
    return Place(i, clamp(c - f32(i), 0.0, 1.0));
}

// The pixel's coordinate along ln I, in cells (grid_ln: ln of the value floored at the least normal f32).
fn grid_z(v: f32) -> f32 {
    return (log(max(v, MIN_POSITIVE)) - grid.z_min) / grid.cell_z;
}

// Add `v` (already scaled, below 2^32) to the 64-bit fixed-point sum at `at` (low word) and `at + 1` (high word).
// Integer sums are the same in any order, so the grid is the same on every run and every device.
fn add_fixed(at: u32, v: f32) {
    let q = u32(v + 0.5);
    if q == 0u {
        return;
    }
    let old = atomicAdd(&fixed[at], q);
    if old > 0xffffffffu - q {
        atomicAdd(&fixed[at + 1u], 1u);
    }
}

// Trilinear splat of each pixel's homogeneous (w I, w) into the grid. `sum(w I)` is kept relative to each cell's
// own luminance L_k = exp(z_min + k cell_z), where a pixel's I lies within a factor e^cell_z, so that a fixed-point
// sum covers the planes' 18 decades. Each invocation takes SPLAT_RUN neighbouring pixels of a row and sums in
// registers the corners of the pixels that share their 8 cells (most neighbours do), adding to the grid when the
// cells change: fewer atomics, the same sums but for the rounding of the fixed point, and the same on every run.
@compute @workgroup_size(WORKGROUP)
fn splat(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let first = invocation(group, groups, local) * SPLAT_RUN;
    if first >= frame.pixels {
        return;
    }
    let row = grid.gw * grid.gz;
    var base = 0xffffffffu;
    // Per corner (y, x, ln I in that order of bits): (sum w I / L_k, sum w) of the pixels at `base`.
    var acc: array<vec2<f32>, 8>;
    for (var k = 0u; k < SPLAT_RUN; k++) {
        let i = first + k;
        if i >= frame.pixels {
            break;
        }
        let v = plane[i];
        let px = place(f32(i % frame.width) / grid.cell_px, grid.gw);
        let py = place(f32(i / frame.width) / grid.cell_px, grid.gh);
        let c = max(grid_z(v), 0.0);
        let pz = place(c, grid.gz);
        let at = (py.i * grid.gw + px.i) * grid.gz + pz.i;
        if at != base {
            flush_corners(base, acc, row);
            base = at;
            acc = array<vec2<f32>, 8>();
        }
        let rel = array<f32, 2>(exp((c - f32(pz.i)) * grid.cell_z), exp((c - f32(pz.i + 1u)) * grid.cell_z));
        let wy = array<f32, 2>(1.0 - py.t, py.t);
        let wx = array<f32, 2>(1.0 - px.t, px.t);
        let wz = array<f32, 2>(1.0 - pz.t, pz.t);
        for (var j = 0u; j < 8u; j++) {
            let w = wy[j >> 2u] * wx[(j >> 1u) & 1u] * wz[j & 1u];
            acc[j] += vec2<f32>(w * rel[j & 1u], w);
        }
    }
    flush_corners(base, acc, row);
}

// Add the corner sums of the pixels at `base` (none: 0xffffffff) to the grid.
fn flush_corners(base: u32, acc: array<vec2<f32>, 8>, row: u32) {
    if base == 0xffffffffu {
        return;
    }
    for (var j = 0u; j < 8u; j++) {
        let cell = base + (j >> 2u) * row + ((j >> 1u) & 1u) * grid.gz + (j & 1u);
        add_fixed(4u * cell, acc[j].x * grid.num_scale);
        add_fixed(4u * cell + 2u, acc[j].y * DEN_SCALE);
    }
}

fn fixed_value(at: u32) -> f32 {
    return f32(atomicLoad(&fixed[at + 1u])) * 4294967296.0 + f32(atomicLoad(&fixed[at]));
}

// The fixed-point grid to float cells (sum w I, sum w).
@compute @workgroup_size(WORKGROUP)
fn resolve(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let c = invocation(group, groups, local);
    if c >= grid.cells {
        return;
    }
    let l_k = exp(grid.z_min + f32(c % grid.gz) * grid.cell_z);
    cells_out[c] = vec2<f32>(fixed_value(4u * c) / grid.num_scale * l_k, fixed_value(4u * c + 2u) / DEN_SCALE);
}

// The separable spatial Gaussian of Eq. (8) along x (stride gz) or y (stride gw gz), in cells; zero outside the grid.
fn blur_space(c: u32, at: u32, len: u32, stride: u32) {
    let r = grid.space_radius;
    let lo = max(i32(at) - i32(r), 0);
    let hi = min(at + r, len - 1u);
    let first = c - at * stride;
    var acc = vec2<f32>(0.0);
    for (var k = u32(lo); k <= hi; k++) {
        acc += taps[k + r - at] * cells_in[first + k * stride];
    }
    cells_out[c] = acc;
}

@compute @workgroup_size(WORKGROUP)
fn blur_x(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let c = invocation(group, groups, local);
    if c >= grid.cells {
        return;
    }
    blur_space(c, (c / grid.gz) % grid.gw, grid.gw, grid.gz);
}

@compute @workgroup_size(WORKGROUP)
fn blur_y(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let c = invocation(group, groups, local);
    if c >= grid.cells {
        return;
    }
    blur_space(c, c / (grid.gz * grid.gw), grid.gh, grid.gz * grid.gw);
}

// Eq. (10) along ln I: the cell at z_s gathers the cell at z_s + k with the printed kernel's weight
// g(k cell_z) = taps[range_offset + k + range_below].
@compute @workgroup_size(WORKGROUP)
fn blur_z(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let c = invocation(group, groups, local);
    if c >= grid.cells {
        return;
    }
    let z = c % grid.gz;
    let lo = max(i32(z) - i32(grid.range_below), 0);
    let hi = min(z + grid.range_above, grid.gz - 1u);
    let first = c - z;
    var acc = vec2<f32>(0.0);
    for (var k = u32(lo); k <= hi; k++) {
        acc += taps[grid.range_offset + k + grid.range_below - z] * cells_in[first + k];
    }
    cells_out[c] = acc;
}

// Trilinear read of sum(w I) / sum(w) at each pixel's (x, y, ln I): its adaptation luminance I_A. Where the grid
// holds no weight the pixel keeps its own value.
@compute @workgroup_size(WORKGROUP)
fn slice(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let i = invocation(group, groups, local);
    if i >= frame.pixels {
        return;
    }
    let v = plane[i];
    let px = place(f32(i % frame.width) / grid.cell_px, grid.gw);
    let py = place(f32(i / frame.width) / grid.cell_px, grid.gh);
    let pz = place(grid_z(v), grid.gz);
    let base = (py.i * grid.gw + px.i) * grid.gz + pz.i;
    let row = grid.gw * grid.gz;
    // In y first, as the CPU grid's row buffer, then bilinearly in x and ln I.
    let c00 = (1.0 - py.t) * cells_in[base] + py.t * cells_in[base + row];
    let c01 = (1.0 - py.t) * cells_in[base + 1u] + py.t * cells_in[base + row + 1u];
    let c10 = (1.0 - py.t) * cells_in[base + grid.gz] + py.t * cells_in[base + row + grid.gz];
    let c11 = (1.0 - py.t) * cells_in[base + grid.gz + 1u] + py.t * cells_in[base + row + grid.gz + 1u];
    let o = (1.0 - px.t) * ((1.0 - pz.t) * c00 + pz.t * c01) + px.t * ((1.0 - pz.t) * c10 + pz.t * c11);
    adapted[i] = select(v, o.x / o.y, o.y > MIN_SLICE_WEIGHT);
}

// The reference, Eq. (8)-(10) by brute force over a window of 3 sigma_s (`taps` holds f(d) for d = 0..radius):
// used where the model's plan finds it cheaper than the grid (small images).
@compute @workgroup_size(WORKGROUP)
fn exact(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let i = invocation(group, groups, local);
    if i >= frame.pixels {
        return;
    }
    let x = i % frame.width;
    let y = i / frame.width;
    let r = grid.exact_radius;
    let i_s = plane[i];
    let sigma_g = grid.sigma_g_relative * i_s;
    let inv = 1.0 / (2.0 * sigma_g * sigma_g);
    let y0 = u32(max(i32(y) - i32(r), 0));
    let y1 = min(y + r + 1u, frame.height);
    let x0 = u32(max(i32(x) - i32(r), 0));
    let x1 = min(x + r + 1u, frame.width);
    var sum = 0.0;
    var k = 0.0;
    for (var py = y0; py < y1; py++) {
        let fy = taps[max(py, y) - min(py, y)];
        for (var px = x0; px < x1; px++) {
            let i_p = plane[py * frame.width + px];
            let d = i_p - i_s;
            let q = d * d * inv;
            if q > MAX_RANGE_EXPONENT {
                continue;
            }
            // Eq. (8) numerator and Eq. (9) normaliser.
            let weight = fy * taps[max(px, x) - min(px, x)] * exp(-q);
            sum += weight * i_p;
            k += weight;
        }
    }
    adapted[i] = sum / k;
}

// Eq. (4), (5), (11), (12), (13) at each pixel from its adaptation maps: display luminance, cd/m².
fn respond(i: u32) -> vec3<f32> {
    let rgb = scene_rgb(i);
    let s = adapted_at(ia_cone[i], ia_rod[i]);
    return display_pixel(rgb, scotopic(rgb), ia_cone[i], ia_rod[i], s.x, s.y, s.z);
}

@compute @workgroup_size(WORKGROUP)
fn respond_display(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let i = invocation(group, groups, local);
    if i >= frame.pixels {
        return;
    }
    store_display(i, respond(i));
}

@compute @workgroup_size(WORKGROUP)
fn respond_sdr8(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
) {
    let i = invocation(group, groups, local);
    if i >= frame.pixels {
        return;
    }
    sdr[i] = pack_sdr8(to_sdr(respond(i)));
}
