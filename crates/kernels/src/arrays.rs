//! Springs in structure-of-arrays order.

/// Springs one field per array, all of one length: spring `s` joins particles `i[s]` and
/// `j[s]` with stiffness `k[s]` (N/m), rest length `rest_length[s]` (m) and damping along the
/// spring `c[s]` (kg/s).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SpringArrays {
    /// First particle of each spring.
    pub i: Vec<u32>,
    /// Second particle of each spring.
    pub j: Vec<u32>,
    /// Stiffness (N/m).
    pub k: Vec<f64>,
    /// Rest length (m); 0 is the linear spring `f_i = -k (x_i - x_j)`.
    pub rest_length: Vec<f64>,
    /// Damping along the spring (kg/s); 0 for a spring without damper.
    pub c: Vec<f64>,
}

impl SpringArrays {
    /// Append spring `i`-`j` of stiffness `k` (N/m), rest length (m) and damping `c` (kg/s).
    ///
    /// # Panics
    /// If `i` or `j` does not fit in a `u32` (over four billion particles).
    pub fn push(&mut self, i: usize, j: usize, k: f64, rest_length: f64, c: f64) {
        let index = |p: usize| u32::try_from(p).expect("particle index fits in u32");
        self.i.push(index(i));
        self.j.push(index(j));
        self.k.push(k);
        self.rest_length.push(rest_length);
        self.c.push(c);
    }

    /// Number of springs.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// True when there are no springs.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_keeps_every_field_in_step() {
        let mut s = SpringArrays::default();
        s.push(3, 7, 10.0, 0.5, 0.25);
        s.push(1, 2, 0.0, 0.0, 0.0);
        assert_eq!(s.len(), 2);
        assert_eq!(
            (s.i[1], s.j[1], s.k[0], s.rest_length[0], s.c[0]),
            (1, 2, 10.0, 0.5, 0.25)
        );
    }
}
