//! Every output bit of the engine stays the same: the fingerprints of
//! examples/output_bits.rs against the committed tests/output_bits.txt, on
//! every instruction set this CPU has.

#[allow(dead_code)]
#[path = "../examples/output_bits.rs"]
mod bits;

use gaitmodes_core::engine::Simd;

#[test]
fn output_bits_match_the_committed_hashes() {
    let expected: Vec<String> = include_str!("output_bits.txt")
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(expected.len(), 5, "tests/output_bits.txt holds five lines");
    for simd in Simd::available() {
        assert_eq!(
            bits::fingerprints(simd),
            expected,
            "output bits changed on {}",
            simd.name()
        );
    }
}
