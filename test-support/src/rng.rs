//! Seeded pseudo-random generators for tests: deterministic, platform
//! independent, and not for anything but tests (no statistical claims
//! beyond "spread enough to exercise the code").
//!
//! Every test that drew from a hand-written copy of one of these draws the
//! same numbers from the shared one: the state recursions are the same,
//! every draw returns the state *after* the step, and each output mapping
//! below is the expression one group of tests used, spelled the same way
//! (so the floating-point results are the same bits).

/// 2⁵³ as `f64`: the 53 high bits of a draw over it are a double in [0, 1).
const TWO_POW_53: f64 = (1u64 << 53) as f64;

/// The 64-bit linear congruential generator
/// `s ← s · 6364136223846793005 + 1442695040888963407 (mod 2⁶⁴)`
/// (Knuth's MMIX constants). The seed is the initial state, used as is;
/// every draw first advances the state, then maps the new state.
///
/// ```
/// use test_support::Lcg;
/// let mut a = Lcg::new(7);
/// let mut b = Lcg::new(7);
/// let x = a.uniform();
/// assert!((0.0..1.0).contains(&x));
/// assert_eq!(b.centred(), x - 0.5);
/// ```
#[derive(Debug, Clone)]
pub struct Lcg {
    state: u64,
}

impl Lcg {
    /// The multiplier of the recursion.
    pub const MULTIPLIER: u64 = 6364136223846793005;
    /// The increment of the recursion.
    pub const INCREMENT: u64 = 1442695040888963407;

    /// A generator whose state is `seed` (any value, zero included).
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Advances the state and returns the new state, all 64 bits (the
    /// low bits of an LCG are poor: map the high ones, as the methods
    /// below do).
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_mul(Self::MULTIPLIER).wrapping_add(Self::INCREMENT);
        self.state
    }

    /// The high 31 bits of the next state, `(s >> 33) as u32`, in
    /// [0, 2³¹): the integer draw of the FMI call-sequence tests.
    pub fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 33) as u32
    }

    /// `next_u32() % n`, in [0, n) (with the slight modulo bias of that,
    /// irrelevant for choosing test operations). `n` must not be zero.
    pub fn below(&mut self, n: u32) -> u32 {
        self.next_u32() % n
    }

    /// The high 53 bits of the next state as a double in [0, 1):
    /// `(s >> 11) as f64 / 2⁵³`, exact.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / TWO_POW_53
    }

    /// `uniform() - 0.5`, in [−0.5, 0.5): the draw of the held- and
    /// ramped-input time-domain tests (model and FMU) and of the 6×6
    /// solver's unit test.
    pub fn centred(&mut self) -> f64 {
        self.uniform() - 0.5
    }

    /// `uniform() * 2.0 - 1.0`, in [−1, 1): the draw of the kernels' unit
    /// tests and of the dynamics contract tests.
    pub fn signed(&mut self) -> f64 {
        self.uniform() * 2.0 - 1.0
    }

    /// `n` draws of [`signed`](Self::signed), the `i`-th multiplied by
    /// `scale[i % scale.len()]` (the scale pattern repeats; `scale` must
    /// not be empty): the random points of the dynamics contract tests.
    pub fn signed_vec(&mut self, n: usize, scale: &[f64]) -> Vec<f64> {
        (0..n).map(|i| self.signed() * scale[i % scale.len()]).collect()
    }
}

/// Marsaglia's 64-bit xorshift generator (shifts 13, 7, 17). The seed is
/// the initial state and must not be zero (zero is a fixed point: every
/// draw would be zero); every draw first advances the state, then maps the
/// new state.
///
/// ```
/// use test_support::XorShift64;
/// let mut r = XorShift64::new(0x9e37_79b9_7f4a_7c15);
/// assert_ne!(r.next_u64(), 0);
/// assert!((-1.0..1.0).contains(&r.signed()));
/// ```
#[derive(Debug, Clone)]
pub struct XorShift64 {
    state: u64,
}

impl XorShift64 {
    /// A generator whose state is `seed` (not zero).
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Advances the state (`x ^= x << 13; x ^= x >> 7; x ^= x << 17`) and
    /// returns the new state, all 64 bits: the bit choice of the
    /// corrupted-state hardening test (`next_u64() % bits`).
    pub fn next_u64(&mut self) -> u64 {
        self.state ^= self.state << 13;
        self.state ^= self.state >> 7;
        self.state ^= self.state << 17;
        self.state
    }

    /// The high 53 bits of the next state as a double in [0, 1):
    /// `(x >> 11) as f64 / 2⁵³`, exact.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / TWO_POW_53
    }

    /// `2.0 * uniform() - 1.0`, in [−1, 1): the draw of the FMI 3.0 tests.
    pub fn signed(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }
}
