//! The one size guard of the dense linear algebra.
//!
//! The time stepping works on band storage (O(n) per step), but the linear analyses
//! form dense matrices whose side grows with the mesh: the global (M, C, K) (3n × 3n
//! each), the exported state-space plant (4n × 4n on the bending DOFs, 6n × 6n on all),
//! the eigen-analyses' state matrix (6n × 6n) and the closed-loop map (9n + r ≤ 10n).
//! A dense side of 30 000 (the 10 000-element mesh the model allows) is 7.2 GB per
//! matrix, which the system refuses after tens of seconds — inside a library call that
//! cannot be interrupted. So every dense path names its kind ([`Dense`]) and calls
//! [`Dense::check`] on the mesh *before* allocating: a mesh whose largest dense matrix
//! would exceed [`MAX_DENSE_BYTES`], or the tighter element cap a kind sets for time (an
//! O(n³) decomposition), is refused as invalid input naming `n_elements`, its value and
//! the largest mesh allowed.

use crate::error::{Error, Result};

/// The most bytes one dense `f64` matrix of an analysis may take: 2²⁷ B = 128 MiB, a
/// 4096 × 4096 matrix (the global matrices of 1365 elements, the bending state-space
/// plant of 1024). A dense path holds at most about eight matrices of its largest size at
/// once (`global_matrices`: M, C, K and their NumPy copies; the state-space plant: those,
/// the bending blocks, M⁻¹K, M⁻¹C and A), so a call stays below about 1 GiB, and its
/// O(side³) factorisations below about 10¹¹ flops (seconds to a minute).
pub const MAX_DENSE_BYTES: usize = 1 << 27;

/// A kind of dense analysis: what it is, its matrix side per element, and a cap on the
/// elements for time (tighter than the memory bound, or `usize::MAX`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dense {
    /// What is formed, as the refusal names it ("a (dense) eigen-analysis").
    pub what: &'static str,
    /// Side of the largest dense matrix per element (an upper bound).
    pub side_per_element: usize,
    /// Element cap for time, or `usize::MAX` for the memory bound alone.
    pub max_elements: usize,
}

impl Dense {
    /// A kind from its parts.
    pub const fn new(what: &'static str, side_per_element: usize, max_elements: usize) -> Self {
        Dense {
            what,
            side_per_element,
            max_elements,
        }
    }

    /// Bytes of the largest dense matrix of this kind for `n_elements` (in f64: no overflow).
    pub fn bytes(&self, n_elements: usize) -> f64 {
        let side = (self.side_per_element as f64) * (n_elements as f64);
        side * side * (std::mem::size_of::<f64>() as f64)
    }

    /// The largest mesh whose largest matrix fits in [`MAX_DENSE_BYTES`].
    pub fn memory_limit(&self) -> usize {
        let entries = MAX_DENSE_BYTES / std::mem::size_of::<f64>();
        let mut side = (entries as f64).sqrt() as usize;
        while side * side > entries {
            side -= 1;
        }
        while (side + 1) * (side + 1) <= entries {
            side += 1;
        }
        side / self.side_per_element.max(1)
    }

    /// The largest mesh allowed: the tighter of the time cap and the memory bound.
    pub fn limit(&self) -> usize {
        self.max_elements.min(self.memory_limit())
    }

    /// `Ok` when a mesh of `n_elements` may be formed densely; otherwise an
    /// [`Error::InvalidParameter`] naming `n_elements`, its value and the largest mesh
    /// (with the byte bound when that is what refuses it). Allocates nothing.
    pub fn check(&self, n_elements: usize) -> Result<()> {
        let limit = self.limit();
        if n_elements <= limit {
            return Ok(());
        }
        let expected = if self.max_elements <= self.memory_limit() {
            format!("at most {limit} elements for {}", self.what)
        } else {
            format!(
                "at most {limit} elements for {}: its largest dense matrix would take {:.3e} \
                 bytes, above the bound of {MAX_DENSE_BYTES} bytes (128 MiB)",
                self.what,
                self.bytes(n_elements)
            )
        };
        Err(Error::invalid("n_elements", n_elements, expected))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_memory_bound_is_the_largest_mesh_that_fits() {
        let k = Dense::new("x", 3, usize::MAX);
        let n = k.memory_limit();
        assert_eq!(n, 1365);
        assert!(k.bytes(n) <= MAX_DENSE_BYTES as f64);
        assert!(k.bytes(n + 1) > MAX_DENSE_BYTES as f64);
        assert_eq!(Dense::new("x", 4, usize::MAX).limit(), 1024);
    }

    #[test]
    fn a_time_cap_keeps_its_own_message() {
        let k = Dense::new("a (dense) eigen-analysis", 6, 400);
        assert!(k.check(400).is_ok());
        let e = k.check(401).unwrap_err().to_string();
        assert_eq!(
            e,
            "`n_elements` = 401 is invalid: expected at most 400 elements for a (dense) eigen-analysis"
        );
    }

    #[test]
    fn a_memory_refusal_names_the_bytes() {
        let k = Dense::new("the dense global matrices", 3, usize::MAX);
        let e = k.check(10_000).unwrap_err().to_string();
        assert!(e.starts_with("`n_elements` = 10000 is invalid: expected at most 1365 elements"));
        assert!(
            e.contains("7.200e9 bytes") && e.contains("134217728 bytes"),
            "{e}"
        );
    }
}
