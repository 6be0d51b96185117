//! Register addresses and bit fields of the ICM-20948 and the AK09916, named as in the
//! datasheets (TDK DS-000189 rev 1.3 §§7–15; the AK09916 map as §7 of
//! `shared/icm20948-facts.md` restates it).
//!
//! Every ICM-20948 register is tied to its user bank in the type, so the driver cannot read
//! a register through the wrong bank.

/// One of the four ICM-20948 user banks, selected with `REG_BANK_SEL`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Bank {
    B0,
    B1,
    B2,
    B3,
}

impl Bank {
    /// The value written to `REG_BANK_SEL` (`USER_BANK` in bits 5:4).
    pub(crate) const fn reg_bank_sel(self) -> u8 {
        match self {
            Bank::B0 => 0x00,
            Bank::B1 => 0x10,
            Bank::B2 => 0x20,
            Bank::B3 => 0x30,
        }
    }
}

/// An ICM-20948 register: its bank and its address inside that bank.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Register {
    pub(crate) bank: Bank,
    pub(crate) address: u8,
}

const fn b0(address: u8) -> Register {
    Register {
        bank: Bank::B0,
        address,
    }
}
const fn b1(address: u8) -> Register {
    Register {
        bank: Bank::B1,
        address,
    }
}
const fn b2(address: u8) -> Register {
    Register {
        bank: Bank::B2,
        address,
    }
}
const fn b3(address: u8) -> Register {
    Register {
        bank: Bank::B3,
        address,
    }
}

/// `REG_BANK_SEL`, at the same address in every bank.
pub(crate) const REG_BANK_SEL: u8 = 0x7F;

impl Register {
    // User bank 0.
    pub(crate) const WHO_AM_I: Self = b0(0x00);
    pub(crate) const USER_CTRL: Self = b0(0x03);
    pub(crate) const LP_CONFIG: Self = b0(0x05);
    pub(crate) const PWR_MGMT_1: Self = b0(0x06);
    pub(crate) const INT_PIN_CFG: Self = b0(0x0F);
    pub(crate) const INT_ENABLE_1: Self = b0(0x11);
    pub(crate) const INT_ENABLE_2: Self = b0(0x12);
    pub(crate) const I2C_MST_STATUS: Self = b0(0x17);
    pub(crate) const INT_STATUS_1: Self = b0(0x1A);
    pub(crate) const INT_STATUS_2: Self = b0(0x1B);
    pub(crate) const ACCEL_XOUT_H: Self = b0(0x2D);
    pub(crate) const EXT_SLV_SENS_DATA_00: Self = b0(0x3B);
    pub(crate) const FIFO_EN_1: Self = b0(0x66);
    pub(crate) const FIFO_EN_2: Self = b0(0x67);
    pub(crate) const FIFO_RST: Self = b0(0x68);
    pub(crate) const FIFO_MODE: Self = b0(0x69);
    pub(crate) const FIFO_COUNTH: Self = b0(0x70);
    pub(crate) const FIFO_R_W: Self = b0(0x72);

    // User bank 1.
    pub(crate) const XA_OFFS_H: Self = b1(0x14);
    pub(crate) const YA_OFFS_H: Self = b1(0x17);
    pub(crate) const ZA_OFFS_H: Self = b1(0x1A);
    pub(crate) const TIMEBASE_CORRECTION_PLL: Self = b1(0x28);

    // User bank 2.
    pub(crate) const GYRO_SMPLRT_DIV: Self = b2(0x00);
    pub(crate) const GYRO_CONFIG_1: Self = b2(0x01);
    pub(crate) const XG_OFFS_USRH: Self = b2(0x03);
    pub(crate) const ODR_ALIGN_EN: Self = b2(0x09);
    pub(crate) const ACCEL_SMPLRT_DIV_1: Self = b2(0x10);
    pub(crate) const ACCEL_CONFIG: Self = b2(0x14);

    // User bank 3.
    pub(crate) const I2C_MST_CTRL: Self = b3(0x01);
    pub(crate) const I2C_SLV0_ADDR: Self = b3(0x03);
    pub(crate) const I2C_SLV0_CTRL: Self = b3(0x05);
    pub(crate) const I2C_SLV4_ADDR: Self = b3(0x13);
    pub(crate) const I2C_SLV4_DO: Self = b3(0x16);
    pub(crate) const I2C_SLV4_DI: Self = b3(0x17);
}

/// Bit fields of the ICM-20948 registers above.
pub(crate) struct BitFlags;

impl BitFlags {
    // PWR_MGMT_1
    pub(crate) const DEVICE_RESET: u8 = 1 << 7;
    /// CLKSEL = 1: PLL when the gyro is on, else the internal oscillator.
    pub(crate) const CLKSEL_AUTO: u8 = 0x01;
    // USER_CTRL
    pub(crate) const FIFO_EN: u8 = 1 << 6;
    pub(crate) const I2C_MST_EN: u8 = 1 << 5;
    // INT_PIN_CFG
    pub(crate) const INT1_ACTL: u8 = 1 << 7;
    pub(crate) const INT1_OPEN: u8 = 1 << 6;
    pub(crate) const INT1_LATCH_EN: u8 = 1 << 5;
    pub(crate) const INT_ANYRD_2CLEAR: u8 = 1 << 4;
    // INT_ENABLE_1 / INT_STATUS_1
    pub(crate) const RAW_DATA_0_RDY: u8 = 1 << 0;
    // INT_ENABLE_2 / INT_STATUS_2: one bit per FIFO, bits 4:0.
    pub(crate) const FIFO_OVERFLOW: u8 = 0x1F;
    // I2C_MST_STATUS
    pub(crate) const I2C_SLV4_DONE: u8 = 1 << 6;
    pub(crate) const I2C_SLV0_NACK: u8 = 1 << 0;
    pub(crate) const I2C_SLV4_NACK: u8 = 1 << 4;
    // FIFO_EN_1
    pub(crate) const SLV_0_FIFO_EN: u8 = 1 << 0;
    // FIFO_EN_2
    pub(crate) const ACCEL_FIFO_EN: u8 = 1 << 4;
    pub(crate) const GYRO_XYZ_FIFO_EN: u8 = 0b1110;
    pub(crate) const TEMP_FIFO_EN: u8 = 1 << 0;
    // FIFO_RST: bits 4:0 assert the reset, 0 releases it.
    pub(crate) const FIFO_RESET_ALL: u8 = 0x1F;
    // FIFO_MODE: 1 = snapshot (when full, new data is dropped); bit 0 is the one FIFO in use.
    pub(crate) const FIFO_MODE_SNAPSHOT: u8 = 0x01;
    // ODR_ALIGN_EN
    pub(crate) const ODR_ALIGN: u8 = 1 << 0;
    // I2C_SLVx_ADDR
    pub(crate) const I2C_SLV_RNW: u8 = 1 << 7;
    // I2C_SLVx_CTRL
    pub(crate) const I2C_SLV_EN: u8 = 1 << 7;
    /// `I2C_MST_CLK` = 7: 345.6 kHz, the datasheet's choice to stay at or below 400 kHz.
    pub(crate) const I2C_MST_CLK_345_6_KHZ: u8 = 7;
}

/// AK09916 registers (on the auxiliary bus behind the ICM-20948).
pub(crate) struct MagRegister;

impl MagRegister {
    pub(crate) const WIA1: u8 = 0x00;
    pub(crate) const WIA2: u8 = 0x01;
    pub(crate) const ST1: u8 = 0x10;
    pub(crate) const CNTL2: u8 = 0x31;
}

/// AK09916 constants.
pub(crate) struct MagBits;

impl MagBits {
    /// 7-bit address of the AK09916 on the auxiliary bus **[not in the ICM-20948 datasheet]**.
    pub(crate) const ADDRESS: u8 = 0x0C;
    /// WIA1, the company id (AKM) **[not in the ICM-20948 datasheet]**.
    pub(crate) const WIA1_VALUE: u8 = 0x48;
    /// WIA2, the device id.
    pub(crate) const WIA2_VALUE: u8 = 0x09;
    /// CNTL3.SRST: soft reset.
    /// ST1.DRDY
    pub(crate) const DRDY: u8 = 1 << 0;
    /// ST1.DOR
    pub(crate) const DOR: u8 = 1 << 1;
    /// ST2.HOFL
    pub(crate) const HOFL: u8 = 1 << 3;
    /// Bytes ST1..ST2 (ST1, six data bytes, a reserved byte, ST2).
    pub(crate) const READ_LEN: u8 = 9;
}

/// `WHO_AM_I` of the ICM-20948.
pub(crate) const DEVICE_ID: u8 = 0xEA;
