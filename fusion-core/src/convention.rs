//! Frame conventions: body frame, ENU navigation frame, NED conversion helpers.
