//! The checks of a row's fields that the trace and truth readers share.

use super::TraceErrorKind;

/// A row's timestamp field (`column`), ns: an integer, never negative.
pub(super) fn time_field(text: &str, column: &'static str) -> Result<i64, TraceErrorKind> {
    let t_ns: i64 = text.parse().map_err(|_| TraceErrorKind::NotANumber {
        column,
        value: text.to_owned(),
    })?;
    if t_ns < 0 {
        return Err(TraceErrorKind::NegativeTime(t_ns));
    }
    Ok(t_ns)
}

/// A row's value field (`column`): a finite number.
pub(super) fn number_field(text: &str, column: &'static str) -> Result<f64, TraceErrorKind> {
    let v: f64 = text.parse().map_err(|_| TraceErrorKind::NotANumber {
        column,
        value: text.to_owned(),
    })?;
    if !v.is_finite() {
        return Err(TraceErrorKind::NotFinite { column });
    }
    Ok(v)
}
