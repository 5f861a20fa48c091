//! The CPU code path of the step and the diagnostics, chosen once when a stepper is
//! built ([`Cpu`]). The core never reads the environment: the binding (and the
//! instruction-counting example) turn `PIPEFLOW_CPU` into a [`Cpu`] with [`Cpu::parse`].

use crate::error::{Error, Result};
use crate::names::{choices, named_enum};

named_enum! {
    /// Which code path the step may take.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
    #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
    pub enum Cpu {
        /// The AVX2 and FMA path where the CPU has them (x86-64), the baseline path otherwise.
        #[default]
        Auto = "auto",
        /// Baseline x86-64 only (for tools such as valgrind 3.19 that do not decode every
        /// AVX2 instruction, and for comparisons). Both paths give the same numbers.
        Baseline = "baseline",
    }
}

impl Cpu {
    /// Parses the value of the setting `name` (for example the environment variable
    /// `PIPEFLOW_CPU`): empty (the default, [`Cpu::Auto`]) or one of [`Cpu::NAMES`].
    pub fn parse(name: &'static str, value: &str) -> Result<Self> {
        if value.is_empty() {
            return Ok(Cpu::default());
        }
        Cpu::from_name(value)
            .ok_or_else(|| Error::invalid(name, format!("{value:?}"), choices(&Cpu::NAMES, '\'')))
    }

    /// Whether the AVX2 path runs: `Auto` on a CPU that reports AVX2 and FMA.
    pub fn wide(self) -> bool {
        match self {
            Cpu::Baseline => false,
            Cpu::Auto => cpu_has_avx2(),
        }
    }
}

fn cpu_has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
