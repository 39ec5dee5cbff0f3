//! Where each block of the state vector y (Eq. 52) sits: [`Layout`], the one definition of
//! the offsets (the table in the docs of [`dynamics`](crate::dynamics)).

use std::ops::Range;

/// Where each block of the state vector y sits for n modes (the table in the module docs):
/// the only place the offsets are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Layout {
    n_modes: usize,
}

impl Layout {
    /// The block names, in their order in y.
    pub const FIELDS: [&'static str; 6] = ["position", "quaternion", "q", "velocity", "omega", "qdot"];

    /// The layout of a model of `n_modes` modes.
    #[inline]
    pub const fn new(n_modes: usize) -> Self {
        Layout { n_modes }
    }
    /// Number of modes n.
    #[inline]
    pub const fn n_modes(&self) -> usize {
        self.n_modes
    }
    /// R_O (3), inertial, m.
    #[inline]
    pub const fn position(&self) -> Range<usize> {
        0..3
    }
    /// Euler parameters Λ = (λ0, λ1, λ2, λ3) (4) of the attitude, body → inertial.
    #[inline]
    pub const fn quaternion(&self) -> Range<usize> {
        3..7
    }
    /// Modal coordinates q (n).
    #[inline]
    pub const fn q(&self) -> Range<usize> {
        7..7 + self.n_modes
    }
    /// Ṙ_O (3), inertial, m/s.
    #[inline]
    pub const fn velocity(&self) -> Range<usize> {
        7 + self.n_modes..10 + self.n_modes
    }
    /// ω (3), body frame, rad/s.
    #[inline]
    pub const fn omega(&self) -> Range<usize> {
        10 + self.n_modes..13 + self.n_modes
    }
    /// Modal rates q̇ (n).
    #[inline]
    pub const fn qdot(&self) -> Range<usize> {
        13 + self.n_modes..13 + 2 * self.n_modes
    }
    /// Length of y, 13 + 2n.
    #[inline]
    pub const fn dim(&self) -> usize {
        13 + 2 * self.n_modes
    }
    /// The range of the block named `field` (one of [`FIELDS`](Self::FIELDS)).
    pub fn range(&self, field: &str) -> Option<Range<usize>> {
        self.blocks().into_iter().find(|(name, _)| *name == field).map(|(_, r)| r)
    }
    /// Every block with its name, in the order of y.
    pub fn blocks(&self) -> [(&'static str, Range<usize>); 6] {
        let f = Self::FIELDS;
        [(f[0], self.position()), (f[1], self.quaternion()), (f[2], self.q()), (f[3], self.velocity()), (f[4], self.omega()), (f[5], self.qdot())]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_layout_tiles_the_state_vector_in_the_order_of_its_names() {
        for n in [0, 1, 3, 10] {
            let lay = Layout::new(n);
            let blocks = lay.blocks();
            assert_eq!(blocks.clone().map(|(name, _)| name), Layout::FIELDS);
            let mut next = 0;
            for (name, r) in blocks {
                assert_eq!(r.start, next, "{name} starts where the previous block ends");
                let len = match name {
                    "position" | "velocity" | "omega" => 3,
                    "quaternion" => 4,
                    _ => n,
                };
                assert_eq!(r.len(), len, "{name}");
                assert_eq!(lay.range(name), Some(r.clone()));
                next = r.end;
            }
            assert_eq!(next, lay.dim());
            assert_eq!(lay.dim(), 13 + 2 * n);
            assert_eq!(lay.range("theta"), None);
        }
    }
}
