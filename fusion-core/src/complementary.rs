//! Complementary filters for roll and pitch.
