//! `SegmentArrays`: its layout, growth, and light equal to the batch call on
//! separate arrays.

use psi_lookup::{LightBatch, PsiTable, Segment, SegmentArrays, SegmentBatch};

fn segment(k: usize) -> Segment {
    let f = k as f32;
    Segment {
        length: 0.001 + (f * 0.37) % 0.1,
        tau_back: 10f32.powf((f * 0.618) % 7.0 - 3.0),
        tau_front: 10f32.powf((f * 0.414) % 7.0 - 3.0),
        color_back: [(f * 0.1) % 1.0, (f * 0.2) % 1.0, (f * 0.3) % 1.0],
        color_front: [(f * 0.7) % 1.0, (f * 0.5) % 1.0, (f * 0.9) % 1.0],
    }
}

#[test]
fn arrays_are_aligned_and_staggered_along_4_kib() {
    for capacity in [1, 63, 64, 65, 1000, 1024, 1088, 4096, 5000] {
        let mut arrays = SegmentArrays::with_capacity(capacity);
        assert!(arrays.capacity() >= capacity);
        for k in 0..capacity {
            arrays.push(&segment(k));
        }
        let (batch, out) = arrays.split();
        let ptrs: Vec<usize> = [batch.length, batch.tau_back, batch.tau_front]
            .into_iter()
            .chain(batch.color_back)
            .chain(batch.color_front)
            .map(|s| s.as_ptr() as usize)
            .chain(out.color.iter().map(|s| s.as_ptr() as usize))
            .chain([out.transmittance.as_ptr() as usize])
            .collect();
        assert_eq!(ptrs.len(), 13);
        for (m, &p) in ptrs.iter().enumerate() {
            assert_eq!(
                p % 64,
                0,
                "capacity {capacity}: array {m} not 64-byte aligned"
            );
            assert_eq!(
                (p - ptrs[0]) % 4096,
                256 * m,
                "capacity {capacity}: array {m} not 256·m bytes along the 4 KiB cycle"
            );
        }
    }
}

#[test]
fn push_grows_and_keeps_every_segment() {
    let mut arrays = SegmentArrays::new();
    assert!(arrays.is_empty());
    assert_eq!(arrays.segment(0), None);
    for k in 0..3000 {
        arrays.push(&segment(k));
        assert!(arrays.capacity() >= arrays.len());
    }
    assert_eq!(arrays.len(), 3000);
    for k in 0..3000 {
        assert_eq!(arrays.segment(k), Some(segment(k)), "segment {k}");
    }
    assert_eq!(arrays.segment(3000), None);
    arrays.integrate(PsiTable::embedded());
    let mut copy = arrays.clone();
    assert_eq!(copy.len(), 3000);
    for k in 0..3000 {
        assert_eq!(copy.segment(k), arrays.segment(k));
        assert_eq!(copy.light(k), arrays.light(k));
    }
    let (batch, out) = copy.split();
    assert_eq!(batch.length.as_ptr() as usize % 64, 0);
    assert_eq!(out.transmittance.as_ptr() as usize % 64, 0);
    assert_eq!(arrays.light(3000), None);
    let capacity = arrays.capacity();
    arrays.clear();
    assert!(arrays.is_empty());
    assert_eq!(arrays.capacity(), capacity);
    arrays.integrate(PsiTable::embedded()); // nothing to do
}

#[test]
fn light_equals_the_batch_call_on_separate_arrays() {
    let table = PsiTable::embedded();
    let n = 2500;
    let mut arrays = SegmentArrays::with_capacity(16);
    let segments: Vec<Segment> = (0..n).map(segment).collect();
    for s in &segments {
        arrays.push(s);
    }
    arrays.integrate(table);

    let input = |f: fn(&Segment) -> f32| segments.iter().map(f).collect::<Vec<f32>>();
    let (l, tb, tf) = (
        input(|s| s.length),
        input(|s| s.tau_back),
        input(|s| s.tau_front),
    );
    let cb = [
        input(|s| s.color_back[0]),
        input(|s| s.color_back[1]),
        input(|s| s.color_back[2]),
    ];
    let cf = [
        input(|s| s.color_front[0]),
        input(|s| s.color_front[1]),
        input(|s| s.color_front[2]),
    ];
    let mut o = vec![vec![0f32; n]; 4];
    let [c0, c1, c2, t] = &mut o[..] else {
        unreachable!()
    };
    table
        .integrate_batch(
            &SegmentBatch {
                length: &l,
                tau_back: &tb,
                tau_front: &tf,
                color_back: [&cb[0], &cb[1], &cb[2]],
                color_front: [&cf[0], &cf[1], &cf[2]],
            },
            &mut LightBatch {
                color: [c0, c1, c2],
                transmittance: t,
            },
        )
        .unwrap();
    // The same kernel on the same values, wherever they live: the same bits.
    for c in 0..3 {
        assert_eq!(arrays.colors()[c], &o[c][..], "channel {c}");
    }
    assert_eq!(arrays.transmittance(), &o[3][..]);
    for (k, s) in segments.iter().enumerate() {
        let one = table.integrate(s);
        let got = arrays.light(k).unwrap();
        assert!((got.transmittance - one.transmittance).abs() <= 1e-6, "{k}");
        for c in 0..3 {
            assert!((got.color[c] - one.color[c]).abs() <= 1e-6, "{k} {c}");
        }
    }
}
