//! Low-level numeric kernels: SIMD dispatch, fast transcendental functions, GEMM and
//! direct convolution. They work on plain slices and know nothing about graphs.

pub mod conv;
pub mod gemm;
pub mod math;
pub mod peak;
pub mod rows;
pub mod simd;
