//! A greedy colouring of constraints: constraints of one colour share no particle, so they may
//! be solved in any order, lanes at a time or across threads, with the same bits.
use std::ops::Range;

/// The colours of a list of constraints between particle pairs, and the order that visits
/// colour 0, then 1, ..., each colour in the constraints' own order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Colouring {
    /// Colour of each constraint, indexed as the input.
    pub colour: Vec<u32>,
    /// The constraints by colour (from [`Colouring::greedy`], within a colour in input order).
    pub order: Vec<u32>,
    /// `order[starts[c]..starts[c + 1]]` are the constraints of colour `c`; one more entry
    /// than there are colours.
    pub starts: Vec<usize>,
}

impl Colouring {
    /// The greedy colouring of the constraints `(i[s], j[s])` in the order given: each takes
    /// the lowest colour that no earlier constraint sharing one of its particles has taken.
    ///
    /// # Panics
    /// If `i` and `j` differ in length.
    pub fn greedy(i: &[u32], j: &[u32]) -> Self {
        assert_eq!(i.len(), j.len(), "one second particle per first");
        let particles = i
            .iter()
            .chain(j)
            .map(|&p| p as usize + 1)
            .max()
            .unwrap_or(0);
        // Colours taken at each particle, one bit per colour, 64 colours per word.
        let mut words = 1;
        let mut taken = vec![0u64; particles];
        let mut colour = Vec::with_capacity(i.len());
        for (&a, &b) in i.iter().zip(j) {
            let (a, b) = (a as usize, b as usize);
            let c = lowest_free(
                &taken[a * words..(a + 1) * words],
                &taken[b * words..(b + 1) * words],
            );
            if c / 64 >= words {
                taken = widen(&taken, words, words + 1);
                words += 1;
            }
            taken[a * words + c / 64] |= 1 << (c % 64);
            taken[b * words + c / 64] |= 1 << (c % 64);
            colour.push(c as u32);
        }
        let colours = colour.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
        let mut starts = vec![0usize; colours + 1];
        for &c in &colour {
            starts[c as usize + 1] += 1;
        }
        for c in 0..colours {
            starts[c + 1] += starts[c];
        }
        let mut next = starts.clone();
        let mut order = vec![0u32; colour.len()];
        for (s, &c) in colour.iter().enumerate() {
            order[next[c as usize]] = s as u32;
            next[c as usize] += 1;
        }
        Self {
            colour,
            order,
            starts,
        }
    }

    /// The same colours with each colour's constraints visited by their lower particle index
    /// (stable: ties in input order), `i`, `j` as given to [`Colouring::greedy`]. A colour's
    /// constraints share no particle, so a pass gives the same bits in either order; this one
    /// walks the particles in memory order, and the halves of a colour split in two (at a
    /// position of the order) touch the two halves of the particles.
    ///
    /// # Panics
    /// If `i` or `j` is shorter than the constraints coloured.
    pub fn by_particle(&self, i: &[u32], j: &[u32]) -> Self {
        let mut order = self.order.clone();
        for c in 0..self.colours() {
            order[self.range(c)].sort_by_key(|&s| i[s as usize].min(j[s as usize]));
        }
        Self {
            colour: self.colour.clone(),
            order,
            starts: self.starts.clone(),
        }
    }

    /// Number of colours.
    pub fn colours(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// The positions in [`Colouring::order`] of colour `c`.
    pub fn range(&self, c: usize) -> Range<usize> {
        self.starts[c]..self.starts[c + 1]
    }
}

/// The lowest colour free at both particles (bits set: taken).
fn lowest_free(a: &[u64], b: &[u64]) -> usize {
    for (w, (x, y)) in a.iter().zip(b).enumerate() {
        let used = x | y;
        if used != u64::MAX {
            return w * 64 + used.trailing_ones() as usize;
        }
    }
    a.len() * 64
}

/// The bit sets of `taken` (`from` words per particle) with `to` words per particle.
fn widen(taken: &[u64], from: usize, to: usize) -> Vec<u64> {
    let mut wide = vec![0u64; taken.len() / from * to];
    for (p, old) in taken.chunks_exact(from).enumerate() {
        wide[p * to..p * to + from].copy_from_slice(old);
    }
    wide
}
