use eyeadapt_model::filter::*;
use eyeadapt_model::{local, Frame, StaticOperator};
use std::time::Instant;
fn main() {
    let (w, h) = (1024usize, 1024usize);
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let pixels: Vec<[f32; 3]> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            let noise = (seed >> 40) as f32 / (1u64 << 24) as f32;
            let base = if (0.6..0.9).contains(&x) && (0.1..0.5).contains(&y) { 5000.0 } else { 0.05 * 1e3f32.powf(y) };
            let l = base * (0.6 + 0.8 * noise);
            [l * 1.1, l, l * 0.8]
        })
        .collect();
    let f = Frame::new(w, h, pixels).unwrap();
    let op = StaticOperator::default();
    for _ in 0..3 {
        let t = Instant::now();
        let (p, s) = local::luminance_planes(&f);
        let t1 = t.elapsed();
        let k = op.kernel(w, h);
        let g = BilateralGrid::default();
        let a = g.filter(&p, &k);
        let t2 = t.elapsed();
        let b = g.filter(&s, &k);
        let t3 = t.elapsed();
        let m = eyeadapt_model::local::AdaptationMaps { cone: a, rod: b };
        let _o = op.respond(&f, &m);
        let t4 = t.elapsed();
        println!("lum {:?} cone {:?} rod {:?} respond {:?}", t1, t2 - t1, t3 - t2, t4 - t3);
    }
}
