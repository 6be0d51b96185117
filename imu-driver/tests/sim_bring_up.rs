//! Bring-up against host-sim: the model ends up configured as the datasheet says, at
//! either address, with one transaction per polled sample and recovery from bus faults.

mod sim_common;
use sim_common::*;

use embedded_hal::i2c::{ErrorKind, NoAcknowledgeSource};
use host_sim::errors::SensorErrors;
use host_sim::faults::{Fault, FaultPlan, Trigger};
use imu_driver::{Address, Config, Error, Icm20948, MagMode};

#[test]
fn sim_init_leaves_the_model_configured_and_sampling_at_225_hz() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 1));
    let mut dev = rig.device(&Config::default());
    {
        let h = rig.bus.borrow();
        assert_eq!(h.register(0, 0x06), 0x01, "PWR_MGMT_1: awake, auto clock");
        assert_eq!(h.register(0, 0x03) & 0x20, 0x20, "USER_CTRL.I2C_MST_EN");
        assert_eq!(h.register(2, 0x00), 4, "GYRO_SMPLRT_DIV");
        assert_eq!(h.register(2, 0x01), 0x1B, "GYRO_CONFIG_1");
        assert_eq!(h.register(2, 0x11), 4, "ACCEL_SMPLRT_DIV_2");
        assert_eq!(h.register(2, 0x14), 0x1B, "ACCEL_CONFIG");
        assert_eq!(h.register(3, 0x03), 0x8C, "I2C_SLV0_ADDR: read 0x0C");
        assert_eq!(h.register(3, 0x05), 0x89, "I2C_SLV0_CTRL: 9 bytes");
        assert_eq!(h.bank(), 0);
    }
    dev.enable_fifo().unwrap();
    rig.advance_ms(2000);
    rig.bus.borrow_mut().catch_up();
    let (ticks, dropped) = rig.bus.borrow().fifo_samples();
    assert!(
        (449..=451).contains(&ticks),
        "{ticks} samples in 2 s at 225 Hz"
    );
    // Unread, the snapshot-mode FIFO keeps its first 42 packets and drops the rest.
    assert_eq!(dropped, ticks - 42);
}

#[test]
fn sim_lab_vendor_preset_samples_at_140_6_hz() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 10.0, 1));
    let mut dev = rig.device(&Config::LAB_VENDOR);
    assert_eq!(
        rig.bus.borrow().register(2, 0x01),
        0x35,
        "±1000 dps, DLPFCFG 6"
    );
    assert_eq!(rig.bus.borrow().register(2, 0x14), 0x31, "±2 g, DLPFCFG 6");
    dev.enable_fifo().unwrap();
    rig.advance_ms(256); // 36 samples
    let mut buf = [0; 512];
    let read = dev.read_fifo(&mut buf, None).unwrap();
    assert!((35..=37).contains(&read.packets), "{}", read.packets);
    assert!((dev.nominal_odr_hz() - 140.625).abs() < 1e-4);
}

#[test]
fn sim_alternative_address_and_an_empty_one() {
    let h = hat("stationary", &SensorErrors::ideal(), 5.0, 1).at_address(0x69);
    let mut delay = h.delay();
    let mut dev = Icm20948::new(h, Address::Alternative);
    dev.init(&mut delay, &Config::default()).unwrap();
    assert!(dev.read_sample().unwrap().accel_mps2[2] > 9.7);
    let h = dev.destroy();

    let mut dev = Icm20948::new(h.at_address(0x68), Address::Alternative);
    let err = dev.init(&mut delay, &Config::default()).unwrap_err();
    assert_eq!(
        err,
        Error::NotFound {
            address: 0x69,
            error: ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
        }
    );
    assert!(err.to_string().contains("0x68 (Address::Default)"), "{err}");
}

#[test]
fn sim_a_polled_sample_is_one_transaction_without_a_bank_switch() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 5.0, 1));
    let mut dev = rig.device(&Config::default());
    let before = rig.bus.borrow().stats();
    for _ in 0..100 {
        rig.advance_ms(5);
        dev.read_sample().unwrap();
    }
    let after = rig.bus.borrow().stats();
    assert_eq!(after.transactions - before.transactions, 100);
    assert_eq!(after.bank_switches, before.bank_switches);
    assert_eq!(after.bytes_read - before.bytes_read, 100 * 23);
}

#[test]
fn sim_data_ready_rises_once_per_sample() {
    let rig = Rig::new(hat("stationary", &SensorErrors::ideal(), 5.0, 1));
    let config = Config {
        magnetometer: MagMode::Off,
        ..Config::default()
    };
    let mut dev = rig.device(&config);
    dev.data_ready().unwrap();
    let mut ready = 0;
    // Poll every 0.5 ms for 1 s: each sample is seen exactly once.
    for _ in 0..2000 {
        rig.clock.advance_ns(500_000);
        if dev.data_ready().unwrap() {
            ready += 1;
            dev.read_sample().unwrap();
        }
    }
    assert!((224..=226).contains(&ready), "{ready}");
}

#[test]
fn sim_a_nack_burst_during_init_is_reported_and_a_retry_succeeds() {
    let mut h = hat("stationary", &SensorErrors::ideal(), 5.0, 1);
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTransaction(1),
        Fault::NackBurst { transactions: 2 },
    ));
    let mut delay = h.delay();
    let mut dev = Icm20948::new(h, Address::Default);
    // A NACK on the first access looks like an absent chip.
    assert_eq!(
        dev.init(&mut delay, &Config::default()),
        Err(Error::NotFound {
            address: 0x68,
            error: ErrorKind::NoAcknowledge(NoAcknowledgeSource::Address)
        })
    );
    // The fault plan's second NACK hits the retry's first transaction.
    assert!(dev.init(&mut delay, &Config::default()).is_err());
    dev.init(&mut delay, &Config::default()).unwrap();
    assert!(dev.read_sample().unwrap().accel_mps2[2] > 9.7);
}

#[test]
fn sim_transient_bus_errors_during_a_magnetometer_poll_are_reported() {
    let mut h = hat("stationary", &SensorErrors::ideal(), 5.0, 1);
    // Transaction 10 is inside the slave-4 set-up of the AK09916.
    h.set_faults(FaultPlan::new().with(
        Trigger::AtTransaction(10),
        Fault::BusErrors { transactions: 1 },
    ));
    let mut delay = h.delay();
    let mut dev = Icm20948::new(h, Address::Default);
    assert!(matches!(
        dev.init(&mut delay, &Config::default()),
        Err(Error::I2c(ErrorKind::Bus))
    ));
    dev.init(&mut delay, &Config::default()).unwrap();
}
