//! Allan deviation: streaming octave-tau accumulators.
