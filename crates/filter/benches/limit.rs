//! This machine's limit for the particle filter's step, and how near the step
//! comes to it: `cargo bench --workspace --bench limit` (docs/PERFORMANCE.md).
//!
//! 1. Peak vector arithmetic per core: independent chains of fused
//!    multiply-adds (FMA alone, and FMA beside adds, the step's mix) at every
//!    lane width up to the widest register this CPU has, in f32 and f64.
//! 2. Memory bandwidth: the triad a = b + s·c over 3 × 256 MB, on one and two
//!    threads.
//! 3. The lane operations one f32 node-step needs, part by part, counted from
//!    the kernels ([`NODE_STEP`]), and the node-steps/s that would reach peak.
//! 4. The measured node-steps/s of whole filter runs (chain15 Kuramoto, the
//!    study's settings, 500 f32 particles, 100 s, one thread) and the fraction
//!    of that limit they reach.
//!
//! An f64 or 64-bit integer lane operation fills two f32 lanes of a register,
//! so it counts as two f32 lane operations. The peak kernels are written with
//! `std::arch` intrinsics: plain loops over lane arrays are not reliably
//! vectorised, and the peak must be the instructions' own.
#![allow(clippy::print_stdout)]

use std::hint::black_box;
use std::time::Instant;

use netobs_dynamics::{KuramotoParams, Model, SensorSet, TimeGrid, VarMask};
use netobs_filter::{Experiment, FilterParams, Precision};
use netobs_topology::Graph;

/// Independent FMA chains: enough to cover the FMA latency (4–5 cycles) on two
/// FMA pipes; with [`ADD_CHAINS`] and the two constants they fill 16 registers.
const CHAINS: usize = 10;
/// Independent add chains beside them (the mixed measurement).
const ADD_CHAINS: usize = 4;
/// Loop trips per timing.
const TRIPS: usize = 4_000_000;

/// One part of the node-step: its name, its f32-lane operations per node-step,
/// and how they are counted.
struct Part {
    name: &'static str,
    ops: f64,
    counted: &'static str,
}

/// chain15: 14 edges over 15 nodes; each particle's f64 weight work is shared
/// by its 15 node-steps.
const EDGES_PER_NODE: f64 = 14.0 / 15.0;
const NODES: f64 = 15.0;

/// The f32 node-step of the study's filter (Kuramoto on chain15, 2 measured
/// nodes), counted from the kernels' source.
const NODE_STEP: [Part; 4] = [
    Part {
        name: "coupling f (sines and sums)",
        ops: EDGES_PER_NODE * 16.0 + 2.0,
        counted: "per edge: the phase difference 1, `Lanes32::sine` 13 (reduction 5, polynomial 5, sign 2, z 1), \
                  the two ends' sums 2; per node: ω + K·Σ 2",
    },
    Part {
        name: "Euler update and finiteness",
        ops: 6.0,
        counted: "x + Δt·f + σ_w·ξ 4, the finiteness term 0·x and its sum 2",
    },
    Part {
        name: "Gaussian draw",
        ops: 3.0 + 51.0 / 2.0,
        counted: "xoshiro256+ 12 u64 ops per 64 bits (one per normal pair: 24 f32-lane ops, 3 per normal with \
                  two outputs per 16 normals), Box–Muller per pair 51 (u₁ 3, −2 ln u₁ 23 with one division, √ 1, \
                  the angle 4, its sin and cos 10, the quadrant 8, the two products 2)",
    },
    Part {
        name: "weights and estimate (f64, per particle / 15)",
        ops: 2.0 * 103.0 / NODES,
        counted: "per particle in f64: two likelihoods 10, finiteness check 2, max 1, ℓ − max 1, \
                  exp 39 (a degree-13 polynomial, unfused), sum, scale, Σw² 4, the estimate's 15 dot products 45, \
                  the log-weights' shift 1",
    },
];

/// `CHAINS` independent chains a ← a·m + c for `TRIPS` trips and, with `adds`,
/// `ADD_CHAINS` chains b ← b + c beside them, one kernel per register type;
/// each returns a value depending on every chain so nothing is elided.
macro_rules! chains {
    ($($name:ident: $features:literal, $reg:ty, $elem:ty, $set1:ident, $fmadd:ident, $add:ident;)*) => {$(
        #[target_feature(enable = $features)]
        fn $name(adds: bool) -> $elem {
            use std::arch::x86_64::*;
            let (m, c) = ($set1(black_box(0.999_999)), $set1(black_box(1e-7)));
            let mut a: [$reg; CHAINS] = [$set1(1.0); CHAINS];
            let mut b: [$reg; ADD_CHAINS] = [$set1(0.5); ADD_CHAINS];
            for _ in 0..TRIPS {
                for v in &mut a {
                    *v = $fmadd(*v, m, c);
                }
                if adds {
                    for v in &mut b {
                        *v = $add(*v, c);
                    }
                }
            }
            let all = a.iter().chain(&b).fold($set1(0.0), |s, &v| $add(s, v));
            bytemuck::cast::<$reg, [$elem; size_of::<$reg>() / size_of::<$elem>()]>(all).iter().sum()
        }
    )*};
}

/// The same chains on one lane: the scalar FMA instruction.
macro_rules! scalar_chains {
    ($($name:ident: $elem:ty;)*) => {$(
        #[target_feature(enable = "fma")]
        fn $name(adds: bool) -> $elem {
            let (m, c) = (black_box(0.999_999 as $elem), black_box(1e-7 as $elem));
            let mut a = [1.0 as $elem; CHAINS];
            let mut b = [0.5 as $elem; ADD_CHAINS];
            for _ in 0..TRIPS {
                for v in &mut a {
                    *v = v.mul_add(m, c);
                }
                if adds {
                    for v in &mut b {
                        *v += c;
                    }
                }
            }
            a.iter().chain(&b).sum()
        }
    )*};
}

scalar_chains! {
    f32x1: f32;
    f64x1: f64;
}
chains! {
    f32x4: "fma", __m128, f32, _mm_set1_ps, _mm_fmadd_ps, _mm_add_ps;
    f32x8: "avx2,fma", __m256, f32, _mm256_set1_ps, _mm256_fmadd_ps, _mm256_add_ps;
    f32x16: "avx512f", __m512, f32, _mm512_set1_ps, _mm512_fmadd_ps, _mm512_add_ps;
    f64x2: "fma", __m128d, f64, _mm_set1_pd, _mm_fmadd_pd, _mm_add_pd;
    f64x4: "avx2,fma", __m256d, f64, _mm256_set1_pd, _mm256_fmadd_pd, _mm256_add_pd;
    f64x8: "avx512f", __m512d, f64, _mm512_set1_pd, _mm512_fmadd_pd, _mm512_add_pd;
}

/// A peak kernel: FMA chains, with adds beside them when asked.
type Kernel = fn(bool) -> f64;

/// Lane operations per second of `run` (which does `lane_ops` of them), best
/// of three.
fn rate(lane_ops: f64, run: impl Fn()) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            run();
            lane_ops / t.elapsed().as_secs_f64()
        })
        .fold(0.0, f64::max)
}

/// Peak lane operations per second of `kernel` at `lanes` lanes: FMA alone
/// (each FMA one operation, two flops), and FMA with adds beside.
fn peak(lanes: usize, kernel: Kernel) -> (f64, f64) {
    let fma_ops = (TRIPS * CHAINS * lanes) as f64;
    let mixed_ops = (TRIPS * (CHAINS + ADD_CHAINS) * lanes) as f64;
    (
        rate(fma_ops, || {
            black_box(kernel(false));
        }),
        rate(mixed_ops, || {
            black_box(kernel(true));
        }),
    )
}

/// Triad bandwidth in bytes/s (two reads and a write of 8 bytes per element),
/// on `threads` threads, best of five.
fn triad(threads: usize) -> f64 {
    const N: usize = 1 << 25;
    let b = vec![1.0f64; N];
    let c = vec![2.0f64; N];
    let mut a = vec![0.0f64; N];
    let s = black_box(3.0);
    let chunk = N / threads;
    (0..5)
        .map(|_| {
            let t = Instant::now();
            std::thread::scope(|scope| {
                for ((a, b), c) in a.chunks_mut(chunk).zip(b.chunks(chunk)).zip(c.chunks(chunk)) {
                    scope.spawn(move || {
                        for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                            *a = b + s * c;
                        }
                    });
                }
            });
            black_box(&a);
            (3 * 8 * N) as f64 / t.elapsed().as_secs_f64()
        })
        .fold(0.0, f64::max)
}

/// Node-steps per second of whole filter runs (median of `rounds`).
fn filter_rate(precision: Precision, rounds: u64) -> f64 {
    let graph = Graph::from_spec_str("chain15").unwrap();
    let model = Model::Kuramoto(KuramotoParams::default().check(&graph, 0).unwrap());
    let params = FilterParams {
        precision,
        ..FilterParams::default()
    };
    let grid = TimeGrid::new(100.0, 0.1).unwrap();
    let x0 = model.initial_state(0);
    let experiment = Experiment::new(model.clone(), model.layout(), &x0, grid, params.check().unwrap(), 0).unwrap();
    let set = SensorSet::parse("1,15", VarMask::single(0), experiment.layout()).unwrap();
    let node_steps = (grid.steps() * params.particles * graph.node_count()) as f64;
    let mut rates: Vec<f64> = (0..rounds)
        .map(|r| {
            let t = Instant::now();
            black_box(experiment.run(&set, r));
            node_steps / t.elapsed().as_secs_f64()
        })
        .collect();
    rates.sort_by(f64::total_cmp);
    rates[rates.len() / 2]
}

fn main() {
    let fma = std::arch::is_x86_feature_detected!("fma");
    let avx2 = fma && std::arch::is_x86_feature_detected!("avx2");
    let avx512 = std::arch::is_x86_feature_detected!("avx512f");
    let level = match (avx512, avx2) {
        (true, _) => "AVX-512",
        (false, true) => "AVX2 + FMA",
        _ => "below AVX2 + FMA",
    };
    println!("feature level: {level}; one core unless stated\n");
    println!("| lanes | FMA alone (G lane-ops/s) | FMA with adds (G lane-ops/s) | FMA GFLOP/s |");
    println!("|---|---|---|---|");
    // SAFETY (every call below): the kernel's target features were detected first.
    #[allow(unsafe_code)]
    let kernels: [(&str, usize, bool, Kernel); 8] = [
        ("f32 × 1", 1, fma, |adds| f64::from(unsafe { f32x1(adds) })),
        ("f32 × 4", 4, fma, |adds| f64::from(unsafe { f32x4(adds) })),
        ("f32 × 8", 8, avx2, |adds| f64::from(unsafe { f32x8(adds) })),
        ("f32 × 16", 16, avx512, |adds| f64::from(unsafe { f32x16(adds) })),
        ("f64 × 1", 1, fma, |adds| unsafe { f64x1(adds) }),
        ("f64 × 2", 2, fma, |adds| unsafe { f64x2(adds) }),
        ("f64 × 4", 4, avx2, |adds| unsafe { f64x4(adds) }),
        ("f64 × 8", 8, avx512, |adds| unsafe { f64x8(adds) }),
    ];
    // The f32 width with the highest FMA rate: (lanes, FMA alone, with adds).
    let mut best_f32 = (0, 0.0, 0.0);
    for (label, lanes, available, kernel) in &kernels {
        if !available {
            continue;
        }
        let (fma, mixed) = peak(*lanes, *kernel);
        if label.starts_with("f32") && fma > best_f32.1 {
            best_f32 = (*lanes, fma, mixed);
        }
        println!(
            "| {label} | {:.2} | {:.2} | {:.1} |",
            fma / 1e9,
            mixed / 1e9,
            2.0 * fma / 1e9
        );
    }
    let (one, two) = (triad(1), triad(2));
    println!(
        "\nmemory bandwidth (triad): {:.1} GB/s on one thread, {:.1} GB/s on two\n",
        one / 1e9,
        two / 1e9
    );

    let total: f64 = NODE_STEP.iter().map(|p| p.ops).sum();
    println!("| part of an f32 node-step | f32 lane-ops | share | counted |");
    println!("|---|---|---|---|");
    for part in &NODE_STEP {
        println!(
            "| {} | {:.1} | {:.0} % | {} |",
            part.name,
            part.ops,
            100.0 * part.ops / total,
            part.counted
        );
    }
    println!("| total | {total:.1} | 100 % | resampling and the ancestor gather are memory moves, not counted |");
    let (lanes, fma_rate, mixed_rate) = best_f32;
    let limit = (fma_rate / total, mixed_rate / total);
    let measured = filter_rate(Precision::F32, 5);
    let measured64 = filter_rate(Precision::F64, 3);
    println!(
        "\nlimit at {lanes} f32 lanes: {:.2e} node-steps/s per core at the FMA-alone rate, {:.2e} at the FMA-with-adds rate",
        limit.0, limit.1
    );
    println!(
        "measured (chain15, 500 particles, 100 s, one thread): f32 {measured:.3e} node-steps/s = {:.0} % and {:.0} % of those; \
         f64 {measured64:.3e}",
        100.0 * measured / limit.0,
        100.0 * measured / limit.1
    );
    // Bytes a node-step moves through the particle buffers: load and store the
    // f32 state (8), the noise batch written and read (8), the f64 weights'
    // passes shared by 15 nodes (about 12 passes of 8 bytes).
    let bytes = 16.0 + 12.0 * 8.0 / NODES;
    println!(
        "bandwidth the measured rate needs if nothing stayed in cache: {:.1} GB/s ({bytes:.1} B per node-step; \
         the 500-particle state is 30 KB, so it stays in L1/L2)",
        measured * bytes / 1e9
    );
}
