//! A seeded mutator for text inputs (TOML, CSV, JSON): byte-level edits, line edits, splices
//! from other corpus entries, and number-aware replacements with the values that break
//! numerical code (0, -0, 1e-300, 1e300, NaN, inf, 2^32, 2^64, ...). Deterministic for a given
//! seed.

/// SplitMix64: a small, fast, seedable generator (no dependency).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability 1/n.
    pub fn one_in(&mut self, n: usize) -> bool {
        self.below(n) == 0
    }
}

/// Numbers that stress parsers, validation and numerics.
pub const INTERESTING_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "-0.0",
    "1",
    "-1",
    "2",
    "0.5",
    "1e-9",
    "1e-300",
    "-1e-300",
    "5e-324",
    "1e300",
    "-1e300",
    "1.7976931348623157e308",
    "1e309",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "+inf",
    "1e9",
    "1e12",
    "65",
    "1000",
    "2147483648",
    "4294967296",
    "9223372036854775807",
    "18446744073709551616",
    "1.0000000000000002",
    "0.1",
    "3e-5",
    "1e-16",
    "1e6",
    "0x10",
    "1_000",
    "1e",
    ".5",
    "5.",
    "--1",
];

/// Tokens that change the structure of TOML, CSV or JSON text.
pub const TOKENS: &[&str] = &[
    "\u{feff}",
    "\n",
    "\r\n",
    "\r",
    ",",
    ", ",
    "\"",
    "'",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    "=",
    " = ",
    ":",
    "#",
    ".",
    "\t",
    "\0",
    "\u{2028}",
    "é",
    "\"\"\"",
    "true",
    "false",
    "null",
    "t",
    "s",
    "kappa",
    "x",
    "y",
    "\"auto\"",
    "[]",
    "{}",
    "likelihood",
    "individuals",
    "bodyparts",
    "coords",
    "scorer",
    "labeled-data",
];

fn is_num_byte(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E')
}

/// Byte ranges of the number-like tokens of `data` (runs of digits, signs, dots and
/// exponents that contain a digit).
fn number_spans(data: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < data.len() {
        if is_num_byte(data[i]) {
            let start = i;
            let mut digit = false;
            while i < data.len() && is_num_byte(data[i]) {
                digit |= data[i].is_ascii_digit();
                i += 1;
            }
            if digit {
                out.push((start, i));
            }
        } else {
            i += 1;
        }
    }
    out
}

/// Start offsets of the lines of `data`, with `data.len()` appended.
fn line_starts(data: &[u8]) -> Vec<usize> {
    let mut v = vec![0];
    for (i, &b) in data.iter().enumerate() {
        if b == b'\n' {
            v.push(i + 1);
        }
    }
    if *v.last().unwrap_or(&0) != data.len() {
        v.push(data.len());
    }
    v
}

/// Applies one to four random edits to `data`; `other` is another corpus entry for splices.
/// The result is at most `max_len` bytes.
pub fn mutate(data: &[u8], other: &[u8], rng: &mut Rng, max_len: usize) -> Vec<u8> {
    let mut d = data.to_vec();
    let n_edits = 1 + rng.below(4);
    for _ in 0..n_edits {
        edit(&mut d, other, rng);
    }
    d.truncate(max_len);
    d
}

fn edit(d: &mut Vec<u8>, other: &[u8], rng: &mut Rng) {
    match rng.below(12) {
        // Number replacement (the most useful edit on these formats: twice the weight).
        0..=2 => {
            let spans = number_spans(d);
            if spans.is_empty() {
                return insert_token(d, rng);
            }
            let (a, b) = spans[rng.below(spans.len())];
            let rep: Vec<u8> = if rng.one_in(4) {
                // A random power of ten or a small perturbation of the old value.
                let old = std::str::from_utf8(&d[a..b])
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
                    .unwrap_or(1.0);
                let e = rng.below(641) as i32 - 320;
                let v = match rng.below(3) {
                    0 => 10f64.powi(e),
                    1 => -old,
                    _ => old * (1.0 + (rng.below(2001) as f64 - 1000.0) * 1e-3),
                };
                format!("{v:e}").into_bytes()
            } else {
                INTERESTING_NUMBERS[rng.below(INTERESTING_NUMBERS.len())]
                    .as_bytes()
                    .to_vec()
            };
            d.splice(a..b, rep);
        }
        3 => insert_token(d, rng),
        // Flip a bit / set a byte.
        4 => {
            if d.is_empty() {
                return;
            }
            let i = rng.below(d.len());
            if rng.one_in(2) {
                d[i] ^= 1 << rng.below(8);
            } else {
                d[i] = rng.below(256) as u8;
            }
        }
        // Delete a short range.
        5 => {
            if d.is_empty() {
                return;
            }
            let a = rng.below(d.len());
            let len = 1 + rng.below(16.min(d.len() - a));
            d.drain(a..a + len);
        }
        // Delete, duplicate or swap lines.
        6..=8 => {
            let ls = line_starts(d);
            if ls.len() < 2 {
                return;
            }
            let nl = ls.len() - 1;
            let i = rng.below(nl);
            let line = d[ls[i]..ls[i + 1]].to_vec();
            match rng.below(3) {
                0 => {
                    d.drain(ls[i]..ls[i + 1]);
                }
                1 => {
                    let reps = if rng.one_in(8) { 1 + rng.below(64) } else { 1 };
                    let mut ins = Vec::new();
                    for _ in 0..reps {
                        ins.extend_from_slice(&line);
                        if !line.ends_with(b"\n") {
                            ins.push(b'\n');
                        }
                    }
                    let at = ls[rng.below(ls.len())];
                    d.splice(at..at, ins);
                }
                _ => {
                    let j = rng.below(nl);
                    if i == j {
                        return;
                    }
                    let (i, j) = (i.min(j), i.max(j));
                    let li = d[ls[i]..ls[i + 1]].to_vec();
                    let lj = d[ls[j]..ls[j + 1]].to_vec();
                    d.splice(ls[j]..ls[j + 1], li);
                    d.splice(ls[i]..ls[i + 1], lj);
                }
            }
        }
        // Splice a line of another entry in.
        9 | 10 => {
            let ls = line_starts(other);
            if ls.len() < 2 {
                return;
            }
            let i = rng.below(ls.len() - 1);
            let line = other[ls[i]..ls[i + 1]].to_vec();
            let at = line_starts(d);
            let at = at[rng.below(at.len())];
            d.splice(at..at, line);
        }
        // Truncate.
        _ => {
            if !d.is_empty() {
                let n = rng.below(d.len());
                d.truncate(n);
            }
        }
    }
}

fn insert_token(d: &mut Vec<u8>, rng: &mut Rng) {
    let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
    let at = if d.is_empty() {
        0
    } else {
        rng.below(d.len() + 1)
    };
    d.splice(at..at, t.iter().copied());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_spans_find_numbers() {
        let s = b"a = 1.5e-3\nb = -2\nname = \"x-y\"";
        let sp = number_spans(s);
        let got: Vec<&[u8]> = sp.iter().map(|&(a, b)| &s[a..b]).collect();
        assert_eq!(got, vec![&b"1.5e-3"[..], &b"-2"[..]]);
    }

    #[test]
    fn mutation_is_deterministic_and_bounded() {
        let seed = b"t_end = 1.0\noutput_interval = 0.01\n";
        let a = mutate(seed, seed, &mut Rng::new(7), 64);
        let b = mutate(seed, seed, &mut Rng::new(7), 64);
        assert_eq!(a, b);
        let mut r = Rng::new(1);
        for _ in 0..1000 {
            assert!(mutate(seed, seed, &mut r, 64).len() <= 64);
        }
    }
}
