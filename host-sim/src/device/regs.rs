//! The simulator's own register definitions, written from the ICM-20948 datasheet
//! (DS-000189 rev 1.3) and the AK09916 facts; deliberately independent of imu-driver, so the
//! two check each other.

#![allow(
    dead_code,
    reason = "the register map is listed whole; the model uses most of it"
)]

/// ICM-20948 7-bit address with AD0 = 0 (the Sense HAT (B)).
pub const ICM_ADDRESS: u8 = 0x68;
/// AK09916 7-bit address on the auxiliary bus.
pub const AK_ADDRESS: u8 = 0x0C;
/// LPS22HB pressure sensor on the Sense HAT (B).
pub const LPS22HB_ADDRESS: u8 = 0x5C;
/// SHTC3 humidity sensor on the Sense HAT (B).
pub const SHTC3_ADDRESS: u8 = 0x70;

/// `REG_BANK_SEL`, in every bank.
pub const REG_BANK_SEL: u8 = 0x7F;

/// User bank 0.
pub mod b0 {
    pub const WHO_AM_I: u8 = 0x00;
    pub const USER_CTRL: u8 = 0x03;
    pub const LP_CONFIG: u8 = 0x05;
    pub const PWR_MGMT_1: u8 = 0x06;
    pub const PWR_MGMT_2: u8 = 0x07;
    pub const INT_PIN_CFG: u8 = 0x0F;
    pub const INT_ENABLE: u8 = 0x10;
    pub const INT_ENABLE_1: u8 = 0x11;
    pub const INT_ENABLE_2: u8 = 0x12;
    pub const INT_ENABLE_3: u8 = 0x13;
    pub const I2C_MST_STATUS: u8 = 0x17;
    pub const INT_STATUS: u8 = 0x19;
    pub const INT_STATUS_1: u8 = 0x1A;
    pub const INT_STATUS_2: u8 = 0x1B;
    pub const INT_STATUS_3: u8 = 0x1C;
    pub const DELAY_TIMEH: u8 = 0x28;
    pub const DELAY_TIMEL: u8 = 0x29;
    pub const ACCEL_XOUT_H: u8 = 0x2D;
    pub const GYRO_XOUT_H: u8 = 0x33;
    pub const TEMP_OUT_H: u8 = 0x39;
    pub const TEMP_OUT_L: u8 = 0x3A;
    pub const EXT_SLV_SENS_DATA_00: u8 = 0x3B;
    pub const EXT_SLV_SENS_DATA_23: u8 = 0x52;
    pub const FIFO_EN_1: u8 = 0x66;
    pub const FIFO_EN_2: u8 = 0x67;
    pub const FIFO_RST: u8 = 0x68;
    pub const FIFO_MODE: u8 = 0x69;
    pub const FIFO_COUNTH: u8 = 0x70;
    pub const FIFO_COUNTL: u8 = 0x71;
    pub const FIFO_R_W: u8 = 0x72;
    pub const DATA_RDY_STATUS: u8 = 0x74;
    pub const FIFO_CFG: u8 = 0x76;

    /// `WHO_AM_I` value.
    pub const DEVICE_ID: u8 = 0xEA;

    // USER_CTRL bits.
    pub const FIFO_EN: u8 = 1 << 6;
    pub const I2C_MST_EN: u8 = 1 << 5;
    pub const I2C_MST_RST: u8 = 1 << 1;
    pub const SRAM_RST: u8 = 1 << 2;
    pub const DMP_RST: u8 = 1 << 3;
    // PWR_MGMT_1 bits.
    pub const DEVICE_RESET: u8 = 1 << 7;
    pub const SLEEP: u8 = 1 << 6;
    pub const LP_EN: u8 = 1 << 5;
    pub const TEMP_DIS: u8 = 1 << 3;
    // INT_PIN_CFG bits.
    pub const BYPASS_EN: u8 = 1 << 1;
    // FIFO_EN_2 bits.
    pub const ACCEL_FIFO_EN: u8 = 1 << 4;
    pub const GYRO_Z_FIFO_EN: u8 = 1 << 3;
    pub const GYRO_Y_FIFO_EN: u8 = 1 << 2;
    pub const GYRO_X_FIFO_EN: u8 = 1 << 1;
    pub const TEMP_FIFO_EN: u8 = 1 << 0;
    // INT_STATUS bits.
    pub const PLL_RDY_INT: u8 = 1 << 2;
    pub const I2C_MST_INT: u8 = 1 << 0;
    // I2C_MST_STATUS bits.
    pub const I2C_SLV4_DONE: u8 = 1 << 6;
}

/// User bank 1.
pub mod b1 {
    pub const SELF_TEST_X_GYRO: u8 = 0x02;
    pub const XA_OFFS_H: u8 = 0x14;
    pub const YA_OFFS_H: u8 = 0x17;
    pub const ZA_OFFS_H: u8 = 0x1A;
    pub const TIMEBASE_CORRECTION_PLL: u8 = 0x28;
}

/// User bank 2.
pub mod b2 {
    pub const GYRO_SMPLRT_DIV: u8 = 0x00;
    pub const GYRO_CONFIG_1: u8 = 0x01;
    pub const GYRO_CONFIG_2: u8 = 0x02;
    pub const XG_OFFS_USRH: u8 = 0x03;
    pub const ODR_ALIGN_EN: u8 = 0x09;
    pub const ACCEL_SMPLRT_DIV_1: u8 = 0x10;
    pub const ACCEL_SMPLRT_DIV_2: u8 = 0x11;
    pub const ACCEL_CONFIG: u8 = 0x14;
    pub const ACCEL_CONFIG_2: u8 = 0x15;
    pub const TEMP_CONFIG: u8 = 0x53;
    pub const MOD_CTRL_USR: u8 = 0x54;
}

/// User bank 3 (auxiliary I2C master).
pub mod b3 {
    pub const I2C_MST_ODR_CONFIG: u8 = 0x00;
    pub const I2C_MST_CTRL: u8 = 0x01;
    pub const I2C_MST_DELAY_CTRL: u8 = 0x02;
    /// `I2C_SLV0_ADDR`; slave n's ADDR/REG/CTRL/DO are at `+ 4·n + 0/1/2/3`.
    pub const I2C_SLV0_ADDR: u8 = 0x03;
    pub const I2C_SLV4_ADDR: u8 = 0x13;
    pub const I2C_SLV4_REG: u8 = 0x14;
    pub const I2C_SLV4_CTRL: u8 = 0x15;
    pub const I2C_SLV4_DO: u8 = 0x16;
    pub const I2C_SLV4_DI: u8 = 0x17;
    // I2C_SLVn_CTRL bits.
    pub const SLV_EN: u8 = 1 << 7;
    pub const SLV_REG_DIS: u8 = 1 << 5;
    pub const SLV_LENG: u8 = 0x0F;
    /// RNW bit of I2C_SLVn_ADDR.
    pub const SLV_RNW: u8 = 1 << 7;
    pub const SLV4_INT_EN: u8 = 1 << 6;
    pub const SLV4_DLY: u8 = 0x1F;
}

/// AK09916.
pub mod ak {
    pub const WIA1: u8 = 0x00;
    pub const WIA2: u8 = 0x01;
    pub const ST1: u8 = 0x10;
    pub const HXL: u8 = 0x11;
    pub const HZH: u8 = 0x16;
    pub const TMPS: u8 = 0x17;
    pub const ST2: u8 = 0x18;
    pub const CNTL2: u8 = 0x31;
    pub const CNTL3: u8 = 0x32;

    pub const WIA1_VALUE: u8 = 0x48;
    pub const WIA2_VALUE: u8 = 0x09;
    pub const DRDY: u8 = 1 << 0;
    pub const DOR: u8 = 1 << 1;
    pub const HOFL: u8 = 1 << 3;
    pub const SRST: u8 = 1 << 0;
}
