//! Stack high-water mark by painting, and the report of a QEMU run (feature `qemu`).
//!
//! [`paint`] fills the free RAM between the end of the statics (`__sheap`, cortex-m-rt's heap
//! start: nothing uses a heap here) and the current stack pointer with a pattern; after the
//! run, the lowest word that no longer holds the pattern is as deep as the stack ever went.
//! The figure counts everything on the stack: cortex-m-rt's reset handler, `main`'s locals
//! (the driver, the AHRS, the estimator and the FIFO buffer live there, not in statics) and
//! the deepest call below them.

// The only unsafe code of the program: each use says why below.
#![deny(unsafe_code)]

use core::ptr::{addr_of, read_volatile, write_volatile};

use cortex_m_semihosting::{debug, hprintln};
use fusion_core::ahrs::Ahrs;

const PAINT: u32 = 0x5AA5_C33C;
/// Words left unpainted below the painter's own stack pointer.
const MARGIN_BYTES: usize = 64;

#[expect(
    unsafe_code,
    reason = "the linker script's symbols are extern statics, declared in an `unsafe extern` block"
)]
unsafe extern "C" {
    /// First free byte after `.bss` and `.uninit` (cortex-m-rt's linker script).
    static __sheap: u32;
    /// Initial stack pointer: the top of RAM (cortex-m-rt's linker script).
    static _stack_start: u32;
}

fn bottom() -> usize {
    addr_of!(__sheap) as usize
}

fn top() -> usize {
    addr_of!(_stack_start) as usize
}

/// Fills the unused stack with [`PAINT`]. Call first thing in `main`.
#[inline(never)]
pub fn paint() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut addr = bottom();
    while addr < sp - MARGIN_BYTES {
        // SAFETY: [__sheap, sp - margin) is RAM that nothing uses yet: below the live stack,
        // above every static, and there is no heap.
        #[expect(unsafe_code, reason = "painting writes the free RAM directly")]
        unsafe {
            write_volatile(addr as *mut u32, PAINT);
        }
        addr += 4;
    }
}

/// Bytes of stack used so far: from the top of RAM down to the lowest overwritten word.
pub fn high_water_bytes() -> usize {
    let mut addr = bottom();
    // SAFETY: reads of RAM between the statics and the stack top, all mapped and aligned.
    #[expect(unsafe_code, reason = "reading the paint back reads the RAM directly")]
    while addr < top() && unsafe { read_volatile(addr as *const u32) } == PAINT {
        addr += 4;
    }
    top() - addr
}

/// Prints the stack high-water mark (the deeper of the set-up's, `setup_bytes`, and the
/// sample loop's, measured since `main` painted again after the set-up), the state sizes and
/// the estimator's result, and ends the QEMU run (exit status 0).
pub fn report(
    ahrs: &Ahrs,
    dr: &crate::Estimator,
    setup_bytes: usize,
    processed: u32,
    still: u32,
    max_x_m: f32,
) -> ! {
    let loop_bytes = high_water_bytes();
    let e = dr.estimate();
    let q = ahrs.quaternion();
    hprintln!("stack_high_water_bytes {}", setup_bytes.max(loop_bytes));
    hprintln!("stack_setup_bytes {}", setup_bytes);
    hprintln!("stack_loop_bytes {}", loop_bytes);
    hprintln!("stack_painted_bytes {}", top() - bottom());
    hprintln!("size_of_ahrs_bytes {}", size_of::<Ahrs>());
    hprintln!(
        "size_of_dead_reckoning_bytes {}",
        size_of::<crate::Estimator>()
    );
    hprintln!(
        "size_of_driver_bytes {}",
        size_of::<imu_driver::Icm20948<crate::fake_imu::FakeImu>>()
            - size_of::<crate::fake_imu::FakeImu>()
    );
    hprintln!(
        "size_of_fake_chip_bytes {}",
        size_of::<crate::fake_imu::FakeImu>()
    );
    hprintln!("size_of_fifo_buffer_bytes {}", crate::BATCH * 12);
    hprintln!("samples {}", processed);
    hprintln!("still_samples {}", still);
    hprintln!("max_x_m {}", max_x_m);
    hprintln!(
        "final_position_m {} {} {}",
        e.position_m[0],
        e.position_m[1],
        e.position_m[2]
    );
    hprintln!("final_q_nb {} {} {} {}", q.w, q.i, q.j, q.k);
    debug::exit(debug::EXIT_SUCCESS);
    // `debug::exit` ends the QEMU run; this only satisfies `-> !`.
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    // `debug::exit` ends the QEMU run; this only satisfies `-> !`.
    loop {
        cortex_m::asm::wfi();
    }
}
