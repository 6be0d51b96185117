//! Rauch-Tung-Striebel smoothing over a fixed window.
