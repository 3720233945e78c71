//! Which shape of the AVX2 pair kernel suits this CPU, read once from `cpuid`.
//!
//! AMD's Zen 1 (family 17h, models below 30h, and Hygon's Dhyana, family 18h) and the AVX2
//! cores before it (family 15h/16h) execute each 256-bit operation as two 128-bit halves, and
//! a 256-bit permute across the halves (`vperm2f128`) as 8 µops with a throughput of one per
//! 3 cycles, against 1 µop on Intel cores and on Zen 2 and later. The pair kernel's scatter
//! turns four pairs' (x, y, z) registers into four per-pair vectors, two of those permutes
//! per vector; on these CPUs it adds each pair's result as a 128-bit (x, y) and a scalar z
//! instead ([`KernelShape::Halves`]), the same IEEE additions in the same order, so the bits
//! do not depend on the choice (`forces::tests` compares both against the portable kernel).

use std::sync::OnceLock;

/// How the AVX2 f64 kernel adds its results to memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelShape {
    /// Each pair's force and torques as one 256-bit (x, y, z, 0) add.
    Wide,
    /// Each as a 128-bit (x, y) add and a scalar z add: no cross-half permutes.
    Halves,
}

impl KernelShape {
    pub fn name(self) -> &'static str {
        match self {
            KernelShape::Wide => "wide (256-bit adds)",
            KernelShape::Halves => "halves (128-bit + scalar adds)",
        }
    }
}

/// The shape for this CPU (see the module doc). `SANDSWIM_PAIR_KERNEL=wide|halves` overrides
/// it, so that both can be timed on one machine; the results are the same bits either way.
pub fn kernel_shape() -> KernelShape {
    static SHAPE: OnceLock<KernelShape> = OnceLock::new();
    *SHAPE.get_or_init(|| match std::env::var("SANDSWIM_PAIR_KERNEL").as_deref() {
        Ok("wide") => KernelShape::Wide,
        Ok("halves") => KernelShape::Halves,
        _ if splits_256_bit_ops() => KernelShape::Halves,
        _ => KernelShape::Wide,
    })
}

/// Whether the CPU executes 256-bit operations as two 128-bit halves (module doc).
fn splits_256_bit_ops() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let (vendor, family, model) = cpu_id();
        let amd_like = vendor == *b"AuthenticAMD" || vendor == *b"HygonGenuine";
        amd_like && (family < 0x17 || (family == 0x17 && model < 0x30) || family == 0x18)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The vendor string and the display family and model (`cpuid` leaves 0 and 1, with the
/// extended family and model folded in as the vendors' manuals define them).
#[cfg(target_arch = "x86_64")]
pub fn cpu_id() -> ([u8; 12], u32, u32) {
    use std::arch::x86_64::__cpuid;
    // (leaves 0 and 1 exist on every x86-64 CPU)
    let (l0, l1) = (__cpuid(0), __cpuid(1));
    let mut vendor = [0u8; 12];
    vendor[..4].copy_from_slice(&l0.ebx.to_le_bytes());
    vendor[4..8].copy_from_slice(&l0.edx.to_le_bytes());
    vendor[8..].copy_from_slice(&l0.ecx.to_le_bytes());
    let base_family = (l1.eax >> 8) & 0xf;
    let base_model = (l1.eax >> 4) & 0xf;
    let family = if base_family == 0xf {
        base_family + ((l1.eax >> 20) & 0xff)
    } else {
        base_family
    };
    let model = if base_family == 0xf || base_family == 0x6 {
        base_model | (((l1.eax >> 16) & 0xf) << 4)
    } else {
        base_model
    };
    (vendor, family, model)
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// This machine's identification is read the way the manuals define it: a known vendor
    /// and a family that x86-64 CPUs report (6 and up for Intel, 0Fh and up for AMD).
    #[test]
    fn cpuid_names_a_known_vendor_and_family() {
        let (vendor, family, _) = cpu_id();
        let name = String::from_utf8_lossy(&vendor).to_string();
        match name.as_str() {
            "GenuineIntel" => assert!(family >= 6, "{name} {family:#x}"),
            "AuthenticAMD" | "HygonGenuine" => assert!(family >= 0xf, "{name} {family:#x}"),
            _ => {}
        }
    }
}
