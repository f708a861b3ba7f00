//! Test-only random data for the kernels' property tests: a xorshift64
//! sequence and a random walk on the lattice (one draw per axis, each a
//! step in `-step..=step`).

/// A xorshift64 sequence and the current point of a random walk.
pub(crate) struct Walk {
    s: u64,
    p: [i32; 3],
    step: i32,
}

impl Walk {
    /// A walk from `centre` with steps up to `step` per axis, its sequence
    /// seeded by `seed` (any value: the state is made odd, never zero).
    pub(crate) fn new(seed: u64, centre: [i32; 3], step: i32) -> Walk {
        Walk {
            s: seed | 1,
            p: centre,
            step,
        }
    }

    /// The next number of the sequence.
    pub(crate) fn rnd(&mut self) -> u64 {
        self.s ^= self.s << 13;
        self.s ^= self.s >> 7;
        self.s ^= self.s << 17;
        self.s
    }

    /// A value in `-step..=step`, one draw.
    pub(crate) fn offset(&mut self) -> i32 {
        (self.rnd() % (2 * self.step as u64 + 1)) as i32 - self.step
    }

    /// The next point of the walk (three draws, x, y, z).
    pub(crate) fn next_point(&mut self) -> [i32; 3] {
        for a in 0..3 {
            self.p[a] += self.offset();
        }
        self.p
    }
}
