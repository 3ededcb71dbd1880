//! The deterministic byte mutator of the fuzz harness: a seeded SplitMix64 stream picks one
//! to four edits per input from the kinds that break decoders — bit flips, interesting
//! integers at aligned offsets (CDR lengths past the end), NaN/∞/1e300 as `f64`, truncation,
//! insertion and deletion, splices with another corpus entry, a wrong CDR encapsulation
//! header, and per-target dictionary tokens (YAML syntax, JSON keys, `--ros-args` flags).
//!
//! Hand-written rather than a crate: `cargo fuzz`/libFuzzer needs nightly, `arbitrary` and
//! `proptest` generate structured values rather than damage encodings, and a 60-line
//! generator whose output depends only on the seed keeps every run reproducible (`seed` is
//! printed with every failure).

/// SplitMix64 (Steele et al. 2014): tiny, fast, and the same stream on every platform and
/// crate version.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`0` for `n == 0`).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }
}

/// 32-bit values that make length and count fields lie.
const INTERESTING_U32: [u32; 10] = [
    0,
    1,
    0x7f,
    0xff,
    0xffff,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_fffe,
    0xffff_ffff,
    10_000,
];

/// `f64` values the navigation core must survive.
const INTERESTING_F64: [f64; 8] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e300,
    -1e300,
    f64::MIN_POSITIVE,
    -0.0,
    1e9,
];

/// Encapsulation headers other than plain CDR LE/BE (PL_CDR, XCDR2, garbage).
const BAD_HEADERS: [[u8; 4]; 5] = [
    [0x00, 0x03, 0x00, 0x00],
    [0x00, 0x07, 0x00, 0x00],
    [0x00, 0x11, 0x00, 0x00],
    [0xff, 0xff, 0xff, 0xff],
    [0x00, 0x00, 0x00, 0x00],
];

/// Largest input the mutator makes, bytes (bounds memory and time per execution).
pub const MAX_LEN: usize = 1 << 20;

/// Edits `input` into a new input: 1–4 random edits (see the module docs). `corpus` supplies
/// splice partners, `dictionary` tokens to insert or overwrite with.
pub fn mutate(rng: &mut Rng, input: &[u8], corpus: &[Vec<u8>], dictionary: &[&[u8]]) -> Vec<u8> {
    let mut out = input.to_vec();
    let edits = 1 + rng.below(4);
    for _ in 0..edits {
        edit(rng, &mut out, corpus, dictionary);
    }
    out.truncate(MAX_LEN);
    out
}

fn edit(rng: &mut Rng, out: &mut Vec<u8>, corpus: &[Vec<u8>], dictionary: &[&[u8]]) {
    let len = out.len();
    match rng.below(12) {
        0 | 1 if len > 0 => {
            let i = rng.below(len);
            out[i] ^= 1 << rng.below(8);
        }
        2 if len > 0 => {
            let i = rng.below(len);
            out[i] = [0x00, 0xff, 0x7f, 0x80, b'\n', b':'][rng.below(6)];
        }
        3 if len >= 4 => {
            // An aligned 32-bit field (CDR aligns lengths to 4 after the 4-byte header).
            let at = rng.below(len / 4) * 4;
            let v = if rng.below(3) == 0 {
                // Just past the end: the classic "length beyond the buffer".
                (len - at + rng.below(16)) as u32
            } else {
                INTERESTING_U32[rng.below(INTERESTING_U32.len())]
            };
            overwrite(out, at, &v.to_le_bytes());
        }
        4 if len >= 8 => {
            let at = 4 + rng.below((len - 4) / 8) * 8;
            let v = INTERESTING_F64[rng.below(INTERESTING_F64.len())];
            overwrite(out, at, &v.to_le_bytes());
        }
        5 => out.truncate(rng.below(len + 1)),
        6 if len > 0 => {
            let start = rng.below(len);
            let end = (start + 1 + rng.below(64)).min(len);
            out.drain(start..end);
        }
        7 if len > 0 => {
            // Duplicate a range (repeated elements, longer arrays than their count).
            let start = rng.below(len);
            let end = (start + 1 + rng.below(256)).min(len);
            let piece = out[start..end].to_vec();
            let at = rng.below(len + 1);
            out.splice(at..at, piece);
        }
        8 if !corpus.is_empty() => {
            let other = &corpus[rng.below(corpus.len())];
            let cut = rng.below(len + 1);
            let from = rng.below(other.len() + 1);
            out.truncate(cut);
            out.extend_from_slice(&other[from..]);
        }
        9 if len >= 4 => overwrite(out, 0, &BAD_HEADERS[rng.below(BAD_HEADERS.len())]),
        10 if !dictionary.is_empty() => {
            let token = dictionary[rng.below(dictionary.len())];
            let at = rng.below(len + 1);
            if rng.below(2) == 0 {
                out.splice(at..at, token.iter().copied());
            } else {
                overwrite(out, at, token);
            }
        }
        _ => {
            let at = rng.below(len + 1);
            let n = 1 + rng.below(16);
            let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
            out.splice(at..at, bytes);
        }
    }
}

/// Overwrites `out[at..]` with `bytes`, extending `out` where they run past its end.
fn overwrite(out: &mut Vec<u8>, at: usize, bytes: &[u8]) {
    let end = at + bytes.len();
    if end > out.len() {
        out.resize(end, 0);
    }
    out[at..end].copy_from_slice(bytes);
}
