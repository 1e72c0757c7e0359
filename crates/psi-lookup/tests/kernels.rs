//! Every SIMD backend this machine has, held to the scalar reference.

use psi_lookup::{AxisMapping, Kernel, LightBatch, Precision, PsiTable, SegmentBatch, TableMeta};

/// Largest allowed difference between a backend and the scalar reference.
const TOLERANCE: f32 = 1e-6;
/// Lengths that exercise every remainder of 4, 8 and 16 lanes.
const LENGTHS: [usize; 16] = [0, 1, 2, 3, 7, 8, 9, 15, 16, 17, 31, 33, 63, 65, 100, 1000];
const SEED: u64 = 0x5eed_2026_1214;

/// SplitMix64: a tiny seeded generator, so failures reproduce.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Depths over every scale plus the special values.
    fn depth(&mut self) -> f32 {
        match self.next() % 16 {
            0 => SPECIAL[(self.next() % SPECIAL.len() as u64) as usize],
            1 => f32::from_bits(self.next() as u32),
            _ => 10f32.powf(self.unit() * 16.0 - 8.0),
        }
    }
}

const SPECIAL: [f32; 14] = [
    0.0,
    -0.0,
    -1.0,
    -1e30,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    1e-45,
    f32::MAX,
    f32::MIN_POSITIVE,
    3e7,
    1e12,
    1e4,
    511.0,
];

fn tables() -> Vec<PsiTable> {
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tables/moreland-512.psit"
    );
    // Moreland's table: its last cells span 0.06 in Ψ, where one ulp of the
    // cell coordinate shows (a difference the fuzz checks once caught).
    let mut out = vec![
        PsiTable::embedded().clone(),
        PsiTable::load(shipped).unwrap(),
    ];
    // A small table on every mapping kind the kernels specialise.
    for (mb, mf) in [
        ("power:1", "power:1"),
        ("power:0.5,scale=0.3", "power:0.25,scale=0.5"),
        ("power:0.4", "power:0.5"),
    ] {
        let (w, h) = (129, 65);
        let mapping_back: AxisMapping = mb.parse().unwrap();
        let mapping_front: AxisMapping = mf.parse().unwrap();
        let values = (0..h)
            .flat_map(|j| (0..w).map(move |i| (j, i)))
            .map(|(j, i)| {
                psi_lookup::exact::psi(
                    mapping_back.node_depth(i, w),
                    mapping_front.node_depth(j, h),
                ) as f32
            })
            .collect();
        let meta = TableMeta {
            width: w,
            height: h,
            mapping_back,
            mapping_front,
            precision: Precision::F32,
            tolerance: 1e-13,
            max_error_estimate: 0.0,
            generator: "test".into(),
        };
        out.push(PsiTable::new(meta, values).unwrap());
    }
    out
}

/// The nine input arrays (length, τ_b, τ_f, C_b, C_f) as a batch.
fn batch_of(inputs: &[Vec<f32>]) -> SegmentBatch<'_> {
    SegmentBatch {
        length: &inputs[0],
        tau_back: &inputs[1],
        tau_front: &inputs[2],
        color_back: [&inputs[3], &inputs[4], &inputs[5]],
        color_front: [&inputs[6], &inputs[7], &inputs[8]],
    }
}

fn same(a: f32, b: f32) -> bool {
    (a.is_nan() && b.is_nan()) || (a - b).abs() <= TOLERANCE || a == b
}

#[test]
fn psi_batch_matches_scalar_on_every_kernel() {
    let mut rng = Rng(SEED);
    for table in tables() {
        for kernel in Kernel::available() {
            for n in LENGTHS {
                let a: Vec<f32> = (0..n).map(|_| rng.depth()).collect();
                let b: Vec<f32> = (0..n).map(|_| rng.depth()).collect();
                let mut got = vec![0f32; n];
                let mut want = vec![0f32; n];
                table.psi_batch_with(kernel, &a, &b, &mut got);
                table.psi_batch_with(Kernel::Scalar, &a, &b, &mut want);
                for k in 0..n {
                    assert!(
                        same(got[k], want[k]),
                        "{kernel} n={n} k={k}: Ψ({:e}, {:e}) = {} vs scalar {}",
                        a[k],
                        b[k],
                        got[k],
                        want[k]
                    );
                    let one = table.psi(a[k], b[k]);
                    assert!(
                        want[k].to_bits() == one.to_bits() || (one.is_nan() && want[k].is_nan())
                    );
                }
            }
        }
    }
}

#[test]
fn integrate_batch_matches_scalar_on_every_kernel() {
    let mut rng = Rng(SEED ^ 1);
    for table in tables() {
        for kernel in Kernel::available() {
            for n in LENGTHS {
                let mut inputs: Vec<Vec<f32>> = (0..3)
                    .map(|_| (0..n).map(|_| rng.depth()).collect())
                    .collect();
                for _ in 0..6 {
                    inputs.push((0..n).map(|_| rng.unit()).collect());
                }
                let batch = batch_of(&inputs);
                let run = |k: Kernel| {
                    let mut o: Vec<Vec<f32>> = vec![vec![0f32; n]; 4];
                    let [c0, c1, c2, t] = &mut o[..] else {
                        unreachable!()
                    };
                    let mut out = LightBatch {
                        color: [c0, c1, c2],
                        transmittance: t,
                    };
                    table.integrate_batch_with(k, &batch, &mut out).unwrap();
                    o
                };
                let got = run(kernel);
                let want = run(Kernel::Scalar);
                for k in 0..n {
                    for c in 0..4 {
                        assert!(
                            same(got[c][k], want[c][k]),
                            "{kernel} n={n} k={k} out{c}: {} vs scalar {} (D={:e} τb={:e} τf={:e})",
                            got[c][k],
                            want[c][k],
                            inputs[0][k],
                            inputs[1][k],
                            inputs[2][k]
                        );
                    }
                }
            }
        }
    }
}

/// Batches of a million segments and more take the kernels' streaming path
/// (prefetch, non-temporal stores after an alignment peel): held to the
/// scalar reference too, with the color outputs at every 4-byte offset of a
/// 64-byte line relative to each other, so that the peel and the
/// per-stream choice of store both vary.
#[test]
fn streamed_batches_match_scalar_on_every_kernel() {
    let mut rng = Rng(SEED ^ 2);
    let n = (1 << 20) + 37;
    let table = PsiTable::embedded();
    let inputs: Vec<Vec<f32>> = (0..9)
        .map(|m| {
            (0..n)
                .map(|_| if m < 3 { rng.depth() } else { rng.unit() })
                .collect()
        })
        .collect();
    let batch = batch_of(&inputs);
    for shifts in [[0, 0, 0, 0], [3, 3, 3, 3], [0, 1, 5, 15], [9, 0, 16, 2]] {
        let run = |k: Kernel| {
            let mut o: Vec<Vec<f32>> = vec![vec![0f32; n + 16]; 4];
            let [c0, c1, c2, t] = &mut o[..] else {
                unreachable!()
            };
            let mut out = LightBatch {
                color: [
                    &mut c0[shifts[0]..shifts[0] + n],
                    &mut c1[shifts[1]..shifts[1] + n],
                    &mut c2[shifts[2]..shifts[2] + n],
                ],
                transmittance: &mut t[shifts[3]..shifts[3] + n],
            };
            table.integrate_batch_with(k, &batch, &mut out).unwrap();
            o.iter()
                .zip(shifts)
                .map(|(v, s)| v[s..s + n].to_vec())
                .collect::<Vec<_>>()
        };
        let want = run(Kernel::Scalar);
        for kernel in Kernel::available() {
            let got = run(kernel);
            for c in 0..4 {
                let bad = (0..n).find(|&k| !same(got[c][k], want[c][k]));
                assert!(
                    bad.is_none(),
                    "{kernel} shifts={shifts:?} out{c} at {bad:?}: {:?} vs scalar {:?}",
                    bad.map(|k| got[c][k]),
                    bad.map(|k| want[c][k])
                );
            }
        }
    }
}

#[test]
fn mismatched_lengths_are_an_error() {
    let table = PsiTable::embedded();
    let x = [1f32; 4];
    let y = [1f32; 3];
    let batch = SegmentBatch {
        length: &x,
        tau_back: &x,
        tau_front: &y,
        color_back: [&x; 3],
        color_front: [&x; 3],
    };
    let mut o = [[0f32; 4]; 4];
    let [c0, c1, c2, t] = &mut o;
    let mut out = LightBatch {
        color: [c0, c1, c2],
        transmittance: t,
    };
    let err = table.integrate_batch(&batch, &mut out).unwrap_err();
    assert!(err.to_string().contains("tau_front"), "{err}");
}

#[test]
fn active_kernel_is_available() {
    assert!(Kernel::active().is_available());
    assert!(Kernel::available().contains(&Kernel::Scalar));
}

#[test]
fn every_pair_of_special_values_matches_scalar() {
    let a: Vec<f32> = SPECIAL.iter().flat_map(|&x| SPECIAL.map(|_| x)).collect();
    let b: Vec<f32> = SPECIAL.iter().flat_map(|_| SPECIAL).collect();
    for table in tables() {
        let mut want = vec![0f32; a.len()];
        table.psi_batch_with(Kernel::Scalar, &a, &b, &mut want);
        for kernel in Kernel::available() {
            let mut got = vec![0f32; a.len()];
            table.psi_batch_with(kernel, &a, &b, &mut got);
            for k in 0..a.len() {
                assert!(
                    same(got[k], want[k]),
                    "{kernel}: Ψ({:e}, {:e}) = {} vs scalar {}",
                    a[k],
                    b[k],
                    got[k],
                    want[k]
                );
            }
        }
    }
}
