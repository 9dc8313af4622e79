//! The nuclei are pinned bit for bit: the committed results (the paper's tables, the fracture
//! studies) were computed on them, so any change to the samplers' bookkeeping must leave every
//! candidate and every accept decision as it was. Each case hashes the bits of every coordinate
//! (FNV-1a over `f64::to_bits`, in order) and the boundary tags; the expected hashes were
//! computed with the grid sampler as it stood when its bookkeeping was first optimised (and
//! with plain RSA), on domains with and without holes, with and without a boundary margin, and
//! for several seeds and sizes.

mod common;
use common::{l_shape, plate_with_holes};
use rbsm_geometry::{Domain, Nuclei, NucleiParams, Sampler, generate_nuclei_with};

fn fnv(nuclei: &Nuclei) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    eat(nuclei.points.len() as u64);
    for (p, t) in nuclei.points.iter().zip(&nuclei.tags) {
        eat(p.x.to_bits());
        eat(p.y.to_bits());
        eat(t.len() as u64);
        for part in t {
            eat(part.0 as u64);
        }
    }
    h
}

fn square(side: f64) -> Domain {
    Domain::try_rectangle(0.0, 0.0, side, side).unwrap()
}

fn hash(domain: &Domain, s: f64, seed: u64, margin: f64, sampler: Sampler) -> u64 {
    let params = NucleiParams {
        boundary_margin: margin,
        ..NucleiParams::new(s, seed)
    };
    fnv(&generate_nuclei_with(domain, &params, sampler).unwrap())
}

#[test]
fn grid_sampler_nuclei_are_bit_identical_to_the_pinned_ones() {
    let got = [
        hash(&square(30.0), 1.0, 1, 0.0, Sampler::Grid),
        hash(&square(30.0), 1.0, 7, 0.0, Sampler::Grid),
        hash(&square(100.0), 1.0, 1, 0.0, Sampler::Grid),
        hash(&square(300.0), 1.0, 3, 0.0, Sampler::Grid),
        hash(&square(100.0), 2.5, 42, 0.0, Sampler::Grid),
        hash(&plate_with_holes(), 1.0, 5, 0.0, Sampler::Grid),
        hash(&plate_with_holes(), 1.5, 9, 0.3, Sampler::Grid),
        hash(&l_shape(), 1.0, 11, 0.0, Sampler::Grid),
        hash(&l_shape(), 2.0, 2, 0.5, Sampler::Grid),
    ];
    let want: [u64; 9] = [
        0x24b5_55e5_3b9e_a57c,
        0x1bbd_064a_0932_28d6,
        0x59ef_7a30_01b8_5754,
        0xadf9_c5e3_e32a_7942,
        0x0ad7_76e8_9497_9fc3,
        0x0065_4816_e786_99f6,
        0x1ce0_52de_6aad_dd8e,
        0x794d_0b96_9538_1f92,
        0x67f8_ddf4_f6ba_2896,
    ];
    assert_eq!(got, want);
}

#[test]
fn plain_rsa_nuclei_are_bit_identical_to_the_pinned_ones() {
    let got = [
        hash(&square(30.0), 1.0, 1, 0.0, Sampler::Plain),
        hash(&plate_with_holes(), 1.0, 5, 0.0, Sampler::Plain),
        hash(&l_shape(), 2.0, 2, 0.5, Sampler::Plain),
    ];
    let want: [u64; 3] = [
        0x18c4_6391_efe6_f0a0,
        0x4121_4e01_cad7_2e88,
        0x0af3_31fa_eca8_ac8c,
    ];
    assert_eq!(got, want);
}
