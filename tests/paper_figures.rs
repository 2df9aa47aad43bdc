//! Sweeps behind the paper's figures are bitwise identical on any rayon
//! thread count. The figures' findings themselves (MODEL.md §8, Figs. 3,
//! 4a, 6, 7) are asserted on the reproduction's numbers in
//! `tests/reproduction.rs`, so the report and the tests cannot drift apart.

use headneck::{reproduce, study::sweep::sweep};

#[test]
fn sweeps_are_bitwise_identical_for_any_thread_count() {
    let spec = reproduce::fig3_spec();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| sweep(&spec, &|| false).unwrap())
    };
    let one = run(1);
    assert!(!one.fra.is_empty());
    for t in [2, 4] {
        let other = run(t);
        assert_eq!(
            (other.fra.len(), other.fla.len(), other.ratio.len()),
            (one.fra.len(), one.fla.len(), one.ratio.len())
        );
        assert!(
            one.fra
                .iter()
                .zip(&other.fra)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert!(
            one.fla
                .iter()
                .zip(&other.fla)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert!(
            one.ratio
                .iter()
                .zip(&other.ratio)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(one.contact, other.contact);
    }
}
