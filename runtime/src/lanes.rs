//! Lane scalars: a value that holds `L` independent `f64` (`L` states of a batch, one per
//! lane) and implements [`Scalar`](crate::Scalar) lane-wise. Every algorithm and every
//! generated function is straight-line code generic over `Scalar` with no branch on a
//! value, so on a lane scalar it computes `L` states per call with the instruction count
//! of one.
//!
//! The lane types wrap the `core::arch` vector registers: `__m256d` under AVX2 + FMA (4
//! lanes), `__m512d` under AVX-512F (8 lanes), each operation one vector instruction.
//! (Plain `[f64; L]` arrays that LLVM re-vectorises were tried first: the generated
//! crate then took over 50 CPU minutes to compile, the SLP vectoriser working on four
//! and eight times the scalar code; with the registers the IR stays the size of the
//! scalar code.) Those instructions need the CPU features, so the types are not public:
//! the hidden macro `__lane_type!` defines one as a private type `V` inside each
//! generated module's kernel module, whose functions are all
//! `#[target_feature(enable = ...)]` and are called only after [`Isa::current`] found the
//! features at run time. A default build (no `target-cpu` flag) gets them too; without
//! them (or off x86-64) the batch path runs the scalar code state by state.
//!
//! The same macro defines a one-lane `V` (`__lane_type!(fma1)`: one `f64` whose `mul_add`
//! is one fused multiply-add): a build without FMA compiles every generated function once
//! more on it, for AVX2 + FMA, and the single calls run those kernels where
//! [`fma_kernels`] says the CPU has them, so a default build's single calls fuse the
//! products that a `target-cpu=native` build fuses by itself.
//!
//! Accuracy: addition, multiplication, division and `sqrt` are IEEE-754 in every lane, as
//! for `f64`. `mul_add` is one fused multiply-add per lane, so lane results equal those
//! of `f64` code that fuses the same products (generated code compiled with FMA, e.g.
//! `target-cpu=native` here) and differ from unfused code by roundings. `sin_cos` is the
//! scalar path's kernel ([`sin_cos_reduced`](crate::scalar::sin_cos_reduced)) on the
//! lanes, its polynomials fused, as they are for `f64` in a build with FMA and in the
//! FMA kernels' one-lane scalar, so it gives those values bit for bit: within 2 ulps of
//! `f64::sin_cos` over +-20 rad and within 3e-16 absolute of it and of the unfused kernel
//! (`tests::lane_sin_cos_within_ulps_of_libm`). A lane
//! whose argument is outside the kernel's range (|x| >= 8e5, or not finite) takes libm's
//! value, and its neighbours keep the kernel's.

#[cfg(target_arch = "x86_64")]
#[doc(hidden)]
pub use core::arch::x86_64 as arch;

/// Defines the private lane type `V` of a generated kernel module: `avx2` (4 lanes of
/// `__m256d`, needs AVX2 and FMA) or `avx512` (8 lanes of `__m512d`, needs AVX-512F).
/// For generated code only: every operation of `V` executes those instructions, so `V`
/// must stay private to functions compiled with the features and called where
/// [`Isa::available`] says the CPU has them.
#[doc(hidden)]
#[macro_export]
macro_rules! __lane_type {
    (avx2 $(, $vis:vis)?) => {
        $crate::__lane_type!(@def [$($vis)?] 4, __m256d, _mm256_set1_pd, _mm256_add_pd, _mm256_sub_pd,
            _mm256_mul_pd, _mm256_div_pd, _mm256_sqrt_pd, _mm256_fmadd_pd,
            _mm256_loadu_pd, _mm256_storeu_pd,
            _mm256_castpd_si256, _mm256_castsi256_pd, _mm256_set1_epi64x, _mm256_and_si256,
            _mm256_andnot_si256, _mm256_or_si256, _mm256_xor_si256, _mm256_add_epi64,
            _mm256_sub_epi64, _mm256_slli_epi64, tile4);
    };
    (avx512 $(, $vis:vis)?) => {
        $crate::__lane_type!(@def [$($vis)?] 8, __m512d, _mm512_set1_pd, _mm512_add_pd, _mm512_sub_pd,
            _mm512_mul_pd, _mm512_div_pd, _mm512_sqrt_pd, _mm512_fmadd_pd,
            _mm512_loadu_pd, _mm512_storeu_pd,
            _mm512_castpd_si512, _mm512_castsi512_pd, _mm512_set1_epi64, _mm512_and_si512,
            _mm512_andnot_si512, _mm512_or_si512, _mm512_xor_si512, _mm512_add_epi64,
            _mm512_sub_epi64, _mm512_slli_epi64, tile8);
    };
    (fma1 $(, $vis:vis)?) => {
        /// One `f64` whose `mul_add` is one fused multiply-add instruction: the scalar of
        /// the single-call kernels a default build compiles for AVX2 + FMA (see
        /// `udq_runtime::lanes::fma_kernels`). Every other operation is `f64`'s own.
        #[derive(Clone, Copy, Debug)]
        #[repr(transparent)]
        $($vis)? struct V(f64);

        impl V {
            /// An array of `f64` as one of `V` (the same bytes: `V` is transparent).
            #[inline(always)]
            fn cast<const N: usize>(x: &[f64; N]) -> &[V; N] {
                // SAFETY: `V` is `repr(transparent)` over `f64`
                unsafe { &*(x as *const [f64; N] as *const [V; N]) }
            }
            #[inline(always)]
            fn cast_mut<const N: usize>(x: &mut [f64; N]) -> &mut [V; N] {
                // SAFETY: as in `cast`
                unsafe { &mut *(x as *mut [f64; N] as *mut [V; N]) }
            }
            /// The fast `sin_cos` kernel on `V` (its polynomials fused), for |x| within
            /// its range.
            #[inline(always)]
            pub fn sin_cos_fused(x: f64) -> (f64, f64) {
                let (shifted, s, c) = $crate::scalar::sin_cos_reduced(V(x));
                $crate::scalar::apply_quadrant(shifted.0, s.0, c.0)
            }
        }
        impl core::ops::Add for V {
            type Output = V;
            #[inline(always)]
            fn add(self, b: V) -> V { V(self.0 + b.0) }
        }
        impl core::ops::Sub for V {
            type Output = V;
            #[inline(always)]
            fn sub(self, b: V) -> V { V(self.0 - b.0) }
        }
        impl core::ops::Mul for V {
            type Output = V;
            #[inline(always)]
            fn mul(self, b: V) -> V { V(self.0 * b.0) }
        }
        impl core::ops::Div for V {
            type Output = V;
            #[inline(always)]
            fn div(self, b: V) -> V { V(self.0 / b.0) }
        }
        impl core::ops::Neg for V {
            type Output = V;
            #[inline(always)]
            fn neg(self) -> V { V(-self.0) }
        }
        impl core::ops::AddAssign for V {
            #[inline(always)]
            fn add_assign(&mut self, b: V) { self.0 += b.0; }
        }
        impl core::ops::SubAssign for V {
            #[inline(always)]
            fn sub_assign(&mut self, b: V) { self.0 -= b.0; }
        }
        impl core::ops::MulAssign for V {
            #[inline(always)]
            fn mul_assign(&mut self, b: V) { self.0 *= b.0; }
        }
        #[allow(unused_unsafe)]
        impl $crate::Scalar for V {
            #[inline(always)]
            fn from_f64(c: f64) -> V { V(c) }
            #[inline(always)]
            fn sin(self) -> V { V(<f64 as $crate::Scalar>::sin(self.0)) }
            #[inline(always)]
            fn cos(self) -> V { V(<f64 as $crate::Scalar>::cos(self.0)) }
            #[inline(always)]
            fn sqrt(self) -> V { V(<f64 as $crate::Scalar>::sqrt(self.0)) }
            /// The fast kernel's, with its polynomials fused as the lane types' are
            /// (`V::sin_cos_fused`), so that a single call and a batch agree bit for bit.
            #[inline(always)]
            fn sin_cos(self) -> (V, V) {
                let (s, c) = $crate::scalar::sin_cos_one_by(self.0, V::sin_cos_fused);
                (V(s), V(c))
            }
            #[inline(always)]
            fn sin_cos_array<const N: usize>(x: [V; N]) -> ([V; N], [V; N]) {
                let mut a = [0.0; N];
                for (a, v) in a.iter_mut().zip(&x) {
                    *a = v.0;
                }
                let (s, c) = $crate::scalar::sin_cos_array_by(a, V::sin_cos_fused);
                let (mut vs, mut vc) = (x, x);
                for ((vs, vc), (s, c)) in vs.iter_mut().zip(&mut vc).zip(s.iter().zip(&c)) {
                    *vs = V(*s);
                    *vc = V(*c);
                }
                (vs, vc)
            }
            #[inline(always)]
            fn mul_add(self, b: V, c: V) -> V {
                V($crate::lanes::fused_mul_add(self.0, b.0, c.0))
            }
            #[inline(always)]
            fn as_f64_mut(x: &mut [V]) -> Option<&mut [f64]> {
                // SAFETY: `V` is `repr(transparent)` over `f64`
                Some(unsafe { &mut *(x as *mut [V] as *mut [f64]) })
            }
        }
    };
    (@def [$($vis:tt)*] $lanes:literal, $reg:ident, $set1:ident, $add:ident, $sub:ident, $mul:ident,
        $div:ident, $sqrt:ident, $fma:ident, $load:ident, $store:ident,
        $to_int:ident, $to_f64:ident, $set1i:ident, $and:ident, $andnot:ident, $or:ident,
        $xor:ident, $addi:ident, $subi:ident, $shl:ident, $tile:ident) => {
        /// `$lanes` lanes of `f64` in one vector register (see `udq_runtime::lanes`).
        #[derive(Clone, Copy, Debug)]
        #[repr(transparent)]
        $($vis)* struct V($crate::lanes::arch::$reg);

        // SAFETY (every `unsafe` below): `V` exists only inside this module's
        // `#[target_feature]` kernels, which run where the CPU has the features; the
        // transmutes are between `[f64; $lanes]` and a register of the same size, for
        // which every bit pattern is valid.
        #[allow(unused_unsafe)]
        impl V {
            #[inline(always)]
            fn to_array(self) -> [f64; $lanes] {
                unsafe { core::mem::transmute::<$crate::lanes::arch::$reg, [f64; $lanes]>(self.0) }
            }
            #[inline(always)]
            fn from_array(a: [f64; $lanes]) -> Self {
                V(unsafe { core::mem::transmute::<[f64; $lanes], $crate::lanes::arch::$reg>(a) })
            }
            /// The rows of a row-major block, lane `l` from row `l` (a short block
            /// repeats its last row, `lanes::gather_rows`).
            #[inline(always)]
            fn gather<const N: usize>(rows: &[f64]) -> [V; N] {
                if rows.len() >= $lanes * N {
                    // a whole block: vector loads of the rows, transposed in registers
                    let a = unsafe { $crate::lanes::$tile::gather::<N>(rows) };
                    // a loop, not `map`: that would be a call without the target features
                    let mut v = [V(unsafe { $crate::lanes::arch::$set1(0.0) }); N];
                    for (v, a) in v.iter_mut().zip(a) {
                        v.0 = a;
                    }
                    return v;
                }
                let a = $crate::lanes::gather_rows::<N, $lanes>(rows);
                let mut v = [V(unsafe { $crate::lanes::arch::$set1(0.0) }); N];
                for (x, r) in v.iter_mut().zip(&a) {
                    x.0 = unsafe { $crate::lanes::arch::$load(r.as_ptr()) };
                }
                v
            }
            /// The lanes back into the rows the block has.
            #[inline(always)]
            fn scatter<const N: usize>(v: &[V; N], rows: &mut [f64]) {
                if rows.len() >= $lanes * N {
                    // a whole block: transposed in registers, one vector store per row
                    // and group of 8 (or 4) entries
                    // SAFETY: `V` is `repr(transparent)` over the register
                    let regs = unsafe { &*(v as *const [V; N] as *const [$crate::lanes::arch::$reg; N]) };
                    return unsafe { $crate::lanes::$tile::scatter::<N>(regs, rows) };
                }
                let mut a = [[0.0; $lanes]; N];
                for (x, r) in a.iter_mut().zip(v) {
                    unsafe { $crate::lanes::arch::$store(x.as_mut_ptr(), r.0) }
                }
                $crate::lanes::scatter_rows(&a, rows)
            }
        }
        #[allow(unused_unsafe)]
        impl core::ops::Add for V {
            type Output = V;
            #[inline(always)]
            fn add(self, b: V) -> V { V(unsafe { $crate::lanes::arch::$add(self.0, b.0) }) }
        }
        #[allow(unused_unsafe)]
        impl core::ops::Sub for V {
            type Output = V;
            #[inline(always)]
            fn sub(self, b: V) -> V { V(unsafe { $crate::lanes::arch::$sub(self.0, b.0) }) }
        }
        #[allow(unused_unsafe)]
        impl core::ops::Mul for V {
            type Output = V;
            #[inline(always)]
            fn mul(self, b: V) -> V { V(unsafe { $crate::lanes::arch::$mul(self.0, b.0) }) }
        }
        #[allow(unused_unsafe)]
        impl core::ops::Div for V {
            type Output = V;
            #[inline(always)]
            fn div(self, b: V) -> V { V(unsafe { $crate::lanes::arch::$div(self.0, b.0) }) }
        }
        impl core::ops::Neg for V {
            type Output = V;
            /// The sign bit flipped in every lane (exact, as `-x` for `f64`).
            #[inline(always)]
            fn neg(self) -> V {
                let mut a = self.to_array();
                for x in a.iter_mut() {
                    *x = -*x;
                }
                V::from_array(a)
            }
        }
        impl core::ops::AddAssign for V {
            #[inline(always)]
            fn add_assign(&mut self, b: V) { *self = *self + b; }
        }
        impl core::ops::SubAssign for V {
            #[inline(always)]
            fn sub_assign(&mut self, b: V) { *self = *self - b; }
        }
        impl core::ops::MulAssign for V {
            #[inline(always)]
            fn mul_assign(&mut self, b: V) { *self = *self * b; }
        }
        #[allow(unused_unsafe)]
        impl $crate::Scalar for V {
            #[inline(always)]
            fn from_f64(c: f64) -> V { V(unsafe { $crate::lanes::arch::$set1(c) }) }
            #[inline(always)]
            fn sin(self) -> V { self.sin_cos().0 }
            #[inline(always)]
            fn cos(self) -> V { self.sin_cos().1 }
            #[inline(always)]
            fn sqrt(self) -> V { V(unsafe { $crate::lanes::arch::$sqrt(self.0) }) }
            #[inline(always)]
            fn sin_cos(self) -> (V, V) {
                let ([s], [c]) = <V as $crate::Scalar>::sin_cos_array([self]);
                (s, c)
            }
            #[inline(always)]
            fn sin_cos_array<const N: usize>(x: [V; N]) -> ([V; N], [V; N]) {
                let (mut s, mut c) = (x, x);
                // one branch-free block for every entry, so that their polynomial chains
                // interleave: the scalar kernel's reduction and polynomials, then its
                // quadrant masks on vector integers (quadrant 0: (s, c); 1: (c, -s);
                // 2: (-s, -c); 3: (-c, s))
                for i in 0..N {
                    let (shifted, si, ci) = $crate::scalar::sin_cos_reduced(x[i]);
                    use $crate::lanes::arch::*;
                    unsafe {
                        let (one, two, three) = ($set1i(1), $set1i(2), $set1i(3));
                        let quadrant = $and($to_int(shifted.0), three);
                        let swap = $subi($set1i(0), $and(quadrant, one)); // ones when odd
                        let (sb, cb) = ($to_int(si.0), $to_int(ci.0));
                        let first = $or($andnot(swap, sb), $and(cb, swap));
                        let second = $or($andnot(swap, cb), $and(sb, swap));
                        let sin_sign = $shl::<62>($and(quadrant, two));
                        let cos_sign = $shl::<62>($and($addi(quadrant, one), two));
                        s[i] = V($to_f64($xor(first, sin_sign)));
                        c[i] = V($to_f64($xor(second, cos_sign)));
                    }
                }
                // every lane of every entry compared, without a branch per lane; a lane
                // out of the kernel's range (rare) then takes libm's value, out of line
                let in_range = x
                    .iter()
                    .fold(true, |ok, v| ok & $crate::scalar::sin_cos_in_range(&v.to_array()));
                if !in_range {
                    let mut xa = [[0.0; $lanes]; N];
                    let (mut sa, mut ca) = (xa, xa);
                    for i in 0..N {
                        (xa[i], sa[i], ca[i]) = (x[i].to_array(), s[i].to_array(), c[i].to_array());
                    }
                    $crate::scalar::patch_out_of_range(
                        xa.as_flattened(),
                        sa.as_flattened_mut(),
                        ca.as_flattened_mut(),
                    );
                    for i in 0..N {
                        (s[i], c[i]) = (V::from_array(sa[i]), V::from_array(ca[i]));
                    }
                }
                (s, c)
            }
            #[inline(always)]
            fn mul_add(self, b: V, c: V) -> V {
                V(unsafe { $crate::lanes::arch::$fma(self.0, b.0, c.0) })
            }
        }
    };
}

/// The vector instruction sets a batch can run on, widest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Isa {
    /// x86-64 AVX-512F with FMA: 8 lanes of `f64`.
    Avx512,
    /// x86-64 AVX2 with FMA: 4 lanes.
    Avx2,
    /// No lane kernels: the scalar `f64` code, one state at a time.
    Scalar,
}

impl Isa {
    /// The number of states one kernel call computes.
    pub const fn lanes(self) -> usize {
        match self {
            Isa::Avx512 => 8,
            Isa::Avx2 => 4,
            Isa::Scalar => 1,
        }
    }
    /// Its name as `udq robots` prints it.
    pub const fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512f+fma (8 x f64)",
            Isa::Avx2 => "avx2+fma (4 x f64)",
            Isa::Scalar => "scalar (1 x f64)",
        }
    }
    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Isa::Scalar => true,
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Isa::Avx2 => {
                std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
            }
            #[cfg(all(feature = "std", target_arch = "x86_64"))]
            Isa::Avx512 => {
                std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("fma")
            }
            #[cfg(all(not(feature = "std"), target_arch = "x86_64"))]
            Isa::Avx2 => cfg!(all(target_feature = "avx2", target_feature = "fma")),
            #[cfg(all(not(feature = "std"), target_arch = "x86_64"))]
            Isa::Avx512 => cfg!(all(target_feature = "avx512f", target_feature = "fma")),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
    /// The widest instruction set this CPU has (detected at run time with `std`, from the
    /// build's target features without). The environment variable `UDQ_ISA` (`avx512`,
    /// `avx2` or `scalar`) asks for a narrower one, e.g. to compare them; one the CPU
    /// lacks is ignored.
    pub fn detect() -> Isa {
        #[cfg(feature = "std")]
        if let Some(isa) = std::env::var("UDQ_ISA")
            .ok()
            .and_then(|v| Isa::parse(&v))
            .filter(|isa| isa.available())
        {
            return isa;
        }
        [Isa::Avx512, Isa::Avx2]
            .into_iter()
            .find(|isa| isa.available())
            .unwrap_or(Isa::Scalar)
    }
    /// [`Isa::detect`], computed once and then read from a cache: what the batch path
    /// runs on (no allocation, no system call after the first call).
    #[inline]
    pub fn current() -> Isa {
        use core::sync::atomic::{AtomicU8, Ordering};
        static CACHE: AtomicU8 = AtomicU8::new(0);
        match CACHE.load(Ordering::Relaxed) {
            1 => Isa::Avx512,
            2 => Isa::Avx2,
            3 => Isa::Scalar,
            _ => {
                let isa = Isa::detect();
                let code = match isa {
                    Isa::Avx512 => 1,
                    Isa::Avx2 => 2,
                    Isa::Scalar => 3,
                };
                CACHE.store(code, Ordering::Relaxed);
                isa
            }
        }
    }
    /// `avx512`, `avx2` or `scalar`.
    pub fn parse(s: &str) -> Option<Isa> {
        match s {
            "avx512" => Some(Isa::Avx512),
            "avx2" => Some(Isa::Avx2),
            "scalar" => Some(Isa::Scalar),
            _ => None,
        }
    }
}

/// `a b + c` with one rounding where the caller is compiled with FMA (the scalar of the
/// single-call kernels, `__lane_type!(fma1)`): `f64::mul_add`, one instruction there and
/// a small intrinsic for LLVM to compile (the SSE intrinsics' insert/extract form made a
/// default release build of the generated crate 3.5x slower). Without `std` there are no
/// such kernels to call ([`fma_kernels`] is false), and this is the unfused `a * b + c`.
#[doc(hidden)]
#[inline(always)]
pub fn fused_mul_add(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(feature = "std"))]
    {
        a * b + c
    }
}

/// Whether a generated robot's single calls run its kernels compiled for AVX2 + FMA:
/// true in a build without FMA (no `target-cpu` flag) where [`Isa::current`] (detected
/// once, cached) has lanes, so not on a CPU without AVX2 + FMA nor under
/// `UDQ_ISA=scalar`. A build with FMA has no such kernels: its plain code already fuses.
#[inline]
pub fn fma_kernels() -> bool {
    #[cfg(all(feature = "std", target_arch = "x86_64", not(target_feature = "fma")))]
    {
        match Isa::current() {
            Isa::Scalar => false,
            Isa::Avx2 => true,
            // the kernels are compiled for AVX2, which AVX-512F does not imply
            Isa::Avx512 => Isa::Avx2.available(),
        }
    }
    #[cfg(not(all(feature = "std", target_arch = "x86_64", not(target_feature = "fma"))))]
    {
        false
    }
}

/// Whole blocks of `L` rows in and out of the lane registers: groups of `L` entries of
/// `L` rows (narrower loads and stores for a last group narrower than `L`, so nothing
/// outside the rows is read or written) transposed in registers. What the lane kernels'
/// `gather` and `scatter` do for a whole block: as scalar copies they took 40 % of a
/// batched `kinematics` (1 thread, AVX-512), as vector gathers and one scalar store per
/// entry.
///
/// # Safety
/// For CPUs with AVX2 (`tile4`) or AVX-512F (`tile8`), and `rows.len() >= L * N`.
#[cfg(target_arch = "x86_64")]
#[doc(hidden)]
pub mod tile8 {
    use super::arch::*;

    /// The 8 x 8 transpose: `r[l][i]` to `out[i][l]`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn transpose(r: [__m512d; 8]) -> [__m512d; 8] {
        let idx = |a: [i64; 8]| unsafe { core::mem::transmute::<[i64; 8], __m512i>(a) };
        // pairs of rows interleaved: t0 = (r0_0 r1_0 r0_2 r1_2 ...), t1 = (r0_1 r1_1 ...)
        let t = [
            _mm512_unpacklo_pd(r[0], r[1]),
            _mm512_unpackhi_pd(r[0], r[1]),
            _mm512_unpacklo_pd(r[2], r[3]),
            _mm512_unpackhi_pd(r[2], r[3]),
            _mm512_unpacklo_pd(r[4], r[5]),
            _mm512_unpackhi_pd(r[4], r[5]),
            _mm512_unpacklo_pd(r[6], r[7]),
            _mm512_unpackhi_pd(r[6], r[7]),
        ];
        // quadruples: u0 = (r0_0 r1_0 r2_0 r3_0 r0_4 r1_4 r2_4 r3_4), u1 entries 1 and 5, ...
        let (a, b) = (
            idx([0, 1, 8, 9, 4, 5, 12, 13]),
            idx([2, 3, 10, 11, 6, 7, 14, 15]),
        );
        let u = [
            _mm512_permutex2var_pd(t[0], a, t[2]),
            _mm512_permutex2var_pd(t[1], a, t[3]),
            _mm512_permutex2var_pd(t[0], b, t[2]),
            _mm512_permutex2var_pd(t[1], b, t[3]),
            _mm512_permutex2var_pd(t[4], a, t[6]),
            _mm512_permutex2var_pd(t[5], a, t[7]),
            _mm512_permutex2var_pd(t[4], b, t[6]),
            _mm512_permutex2var_pd(t[5], b, t[7]),
        ];
        let (lo, hi) = (
            idx([0, 1, 2, 3, 8, 9, 10, 11]),
            idx([4, 5, 6, 7, 12, 13, 14, 15]),
        );
        [
            _mm512_permutex2var_pd(u[0], lo, u[4]),
            _mm512_permutex2var_pd(u[1], lo, u[5]),
            _mm512_permutex2var_pd(u[2], lo, u[6]),
            _mm512_permutex2var_pd(u[3], lo, u[7]),
            _mm512_permutex2var_pd(u[0], hi, u[4]),
            _mm512_permutex2var_pd(u[1], hi, u[5]),
            _mm512_permutex2var_pd(u[2], hi, u[6]),
            _mm512_permutex2var_pd(u[3], hi, u[7]),
        ]
    }

    /// The first `w <= 8` entries at `p` (the other lanes zero): a plain load of a whole
    /// group, a masked one of a shorter one (`w` is a constant where this is inlined).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn load(p: *const f64, w: usize) -> __m512d {
        if w == 8 {
            _mm512_loadu_pd(p)
        } else {
            _mm512_maskz_loadu_pd(mask(w), p)
        }
    }
    /// The first `w <= 8` lanes of `r` to `p`, nothing after them: a plain store of a
    /// whole group, a masked one (one instruction with AVX-512's mask registers) of a
    /// shorter one.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn store(p: *mut f64, w: usize, r: __m512d) {
        if w == 8 {
            _mm512_storeu_pd(p, r)
        } else {
            _mm512_mask_storeu_pd(p, mask(w), r)
        }
    }
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn mask(w: usize) -> __mmask8 {
        (0xffu32 >> (8 - w)) as __mmask8
    }

    super::tile_rows!(8, __m512d, "avx512f", _mm512_setzero_pd);
}

/// [`tile8`] for AVX2: 4 x 4 tiles.
#[cfg(target_arch = "x86_64")]
#[doc(hidden)]
pub mod tile4 {
    use super::arch::*;

    /// The 4 x 4 transpose: `r[l][i]` to `out[i][l]`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn transpose(r: [__m256d; 4]) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(r[0], r[1]); // r0_0 r1_0 r0_2 r1_2
        let t1 = _mm256_unpackhi_pd(r[0], r[1]); // r0_1 r1_1 r0_3 r1_3
        let t2 = _mm256_unpacklo_pd(r[2], r[3]);
        let t3 = _mm256_unpackhi_pd(r[2], r[3]);
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }

    /// The first `w <= 4` entries at `p` (the other lanes zero): a plain load of a whole
    /// group, a masked one of a shorter one (`w` is a constant where this is inlined).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load(p: *const f64, w: usize) -> __m256d {
        if w == 4 {
            return _mm256_loadu_pd(p);
        }
        let m = |i: usize| if i < w { -1i64 } else { 0 };
        _mm256_maskload_pd(p, _mm256_setr_epi64x(m(0), m(1), m(2), m(3)))
    }
    /// The first `w <= 4` lanes of `r` to `p`, nothing after them: a plain store of a
    /// whole group, 128- and 64-bit stores of a shorter one. Not `vmaskmovpd`: its store
    /// form is microcoded on AMD's Zen cores.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn store(p: *mut f64, w: usize, r: __m256d) {
        let lo = _mm256_castpd256_pd128(r);
        match w {
            1 => _mm_store_sd(p, lo),
            2 => _mm_storeu_pd(p, lo),
            3 => {
                _mm_storeu_pd(p, lo);
                _mm_store_sd(p.add(2), _mm256_extractf128_pd::<1>(r));
            }
            _ => _mm256_storeu_pd(p, r),
        }
    }

    super::tile_rows!(4, __m256d, "avx2", _mm256_setzero_pd);
}

/// `gather` and `scatter` of a tile module, from its `transpose`, `load` and `store` (the
/// first `w <= L` entries of a row). Whole groups of `L` entries go in a loop of constant
/// width, plain vector loads and stores; the last group of a row narrower than `L`
/// (`N % L` entries, a constant) after it, so nothing outside the rows is read or written.
#[cfg(target_arch = "x86_64")]
macro_rules! tile_rows {
    ($l:literal, $reg:ident, $feature:literal, $zero:ident) => {
        #[doc = concat!("`N` entries of ", $l, " lanes from ", $l, " rows of `N`.")]
        #[inline]
        #[target_feature(enable = $feature)]
        pub unsafe fn gather<const N: usize>(rows: &[f64]) -> [$reg; N] {
            debug_assert!(rows.len() >= $l * N);
            let mut out = [$zero(); N];
            gather_into::<N>(rows, &mut out);
            out
        }

        /// [`gather`] of `m = rows.len() / N` rows (at most L) into `out`, with zeros in
        /// the lanes from `m` on: what a kernel that packs a few rows of its own needs.
        #[inline]
        #[target_feature(enable = $feature)]
        pub unsafe fn gather_into<const N: usize>(rows: &[f64], out: &mut [$reg; N]) {
            let m = (rows.len() / N.max(1)).min($l);
            let p = rows.as_ptr();
            let full = N / $l * $l;
            let mut c0 = 0;
            while c0 < full {
                gather_group::<N>(p, m, c0, $l, out);
                c0 += $l;
            }
            if N > full {
                gather_group::<N>(p, m, full, N - full, out);
            }
        }

        /// Entries `c0 .. c0 + w` (`w <= L`, a constant where this is inlined, so that
        /// the copies are register moves, not calls to `memcpy`) of the first `m` rows.
        /// Inlined always and without target features of its own, so that it is
        /// inlined, with `load` and `transpose`, into its caller's vector code.
        #[inline(always)]
        unsafe fn gather_group<const N: usize>(
            p: *const f64,
            m: usize,
            c0: usize,
            w: usize,
            out: &mut [$reg; N],
        ) {
            // a loop, not array::from_fn: a closure would not have the target feature
            let mut r = [$zero(); $l];
            for (l, r) in r.iter_mut().enumerate().take(m) {
                *r = load(p.add(l * N + c0), w);
            }
            let t = transpose(r);
            for j in 0..w {
                out[c0 + j] = t[j];
            }
        }

        /// The inverse of [`gather`].
        #[inline]
        #[target_feature(enable = $feature)]
        pub unsafe fn scatter<const N: usize>(v: &[$reg; N], rows: &mut [f64]) {
            debug_assert!(rows.len() >= $l * N);
            let p = rows.as_mut_ptr();
            let full = N / $l * $l;
            let mut c0 = 0;
            while c0 < full {
                scatter_group::<N>(v, p, c0, $l);
                c0 += $l;
            }
            if N > full {
                scatter_group::<N>(v, p, full, N - full);
            }
        }

        /// Entries `c0 .. c0 + w` of `v` into their columns of the L rows (inlined
        /// always, as `gather_group`).
        #[inline(always)]
        unsafe fn scatter_group<const N: usize>(v: &[$reg; N], p: *mut f64, c0: usize, w: usize) {
            let mut t = [$zero(); $l];
            for j in 0..w {
                t[j] = v[c0 + j];
            }
            let r = transpose(t);
            for (l, r) in r.iter().enumerate() {
                store(p.add(l * N + c0), w, *r);
            }
        }
    };
}
#[cfg(target_arch = "x86_64")]
use tile_rows;

/// The rows of a row-major `(m, N)` block (`m = rows.len() / N`, at most `L`) as `N`
/// entries of `L` lanes, lane `l` from row `l`: what a lane kernel loads. Lanes beyond
/// `m` repeat the last row, so a tail shorter than `L` computes copies of a real state,
/// never uninitialised or made-up values.
#[inline(always)]
pub fn gather_rows<const N: usize, const L: usize>(rows: &[f64]) -> [[f64; L]; N] {
    let have = rows.len() / N.max(1);
    let mut out = [[0.0; L]; N];
    for l in 0..L {
        let r = l.min(have.saturating_sub(1));
        for (i, x) in out.iter_mut().enumerate() {
            x[l] = rows.get(r * N + i).copied().unwrap_or(0.0);
        }
    }
    out
}

/// The first `rows.len() / N` lanes of `v` into the rows of a row-major block (the
/// other lanes are dropped).
#[inline(always)]
pub fn scatter_rows<const N: usize, const L: usize>(v: &[[f64; L]; N], rows: &mut [f64]) {
    for (l, row) in rows.chunks_exact_mut(N.max(1)).take(L).enumerate() {
        for (r, x) in row.iter_mut().zip(v) {
            *r = x[l];
        }
    }
}

#[cfg(all(test, feature = "std", target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::Scalar;

    mod avx2 {
        // visible to the tests (generated modules keep it private)
        crate::__lane_type!(avx2, pub(super));
        pub type Lanes = V;
        pub fn gather<const N: usize>(rows: &[f64]) -> [V; N] {
            V::gather(rows)
        }
        pub fn scatter<const N: usize>(v: &[V; N], rows: &mut [f64]) {
            V::scatter(v, rows)
        }
        pub fn lanes(v: V) -> [f64; 4] {
            v.to_array()
        }
        pub fn make(a: [f64; 4]) -> V {
            V::from_array(a)
        }
    }
    use avx2::{lanes, make};

    #[allow(dead_code)] // (the type's array casts, which generated code uses)
    mod fma1 {
        // the FMA kernels' one-lane scalar: the reference the lanes equal bit for bit
        crate::__lane_type!(fma1, pub(super));
        pub fn sin_cos(x: f64) -> (f64, f64) {
            let (s, c) = <V as crate::Scalar>::sin_cos(V(x));
            (s.0, c.0)
        }
    }

    mod avx512 {
        crate::__lane_type!(avx512, pub(super));
        pub fn gather<const N: usize>(rows: &[f64]) -> [[f64; 8]; N] {
            V::gather::<N>(rows).map(V::to_array)
        }
        pub fn scatter<const N: usize>(v: &[[f64; 8]; N], rows: &mut [f64]) {
            V::scatter(&v.map(V::from_array), rows)
        }
    }

    /// A whole block through a kernel's `gather` and `scatter` (register transposes)
    /// equals the scalar copies, and the scatter writes nothing outside the block.
    fn whole_block_round_trip<const N: usize, const L: usize>(
        gather: impl Fn(&[f64]) -> [[f64; L]; N],
        scatter: impl Fn(&[[f64; L]; N], &mut [f64]),
    ) {
        let rows: Vec<f64> = (0..L * N).map(|i| i as f64 * 0.5 - 3.0).collect();
        let g = gather(&rows);
        assert_eq!(g, gather_rows::<N, L>(&rows), "gather, N = {N}, L = {L}");
        // a block in the middle of a larger buffer
        let mut buf = vec![f64::NAN; L * N + 2 * L];
        scatter(&g, &mut buf[L..L + L * N]);
        assert_eq!(&buf[L..L + L * N], &rows[..], "scatter, N = {N}, L = {L}");
        assert!(buf[..L].iter().chain(&buf[L + L * N..]).all(|x| x.is_nan()));
    }

    #[test]
    fn whole_blocks_transpose_in_registers_like_the_scalar_copies() {
        fn each<const N: usize>() {
            if have_avx2() {
                whole_block_round_trip::<N, 4>(
                    |r| avx2::gather::<N>(r).map(lanes),
                    |v, r| avx2::scatter(&v.map(make), r),
                );
            }
            if Isa::Avx512.available() {
                whole_block_round_trip::<N, 8>(avx512::gather::<N>, avx512::scatter::<N>);
            }
        }
        // one entry, a partial tile, exactly one tile, tiles and a remainder, a Jacobian
        each::<1>();
        each::<3>();
        each::<4>();
        each::<7>();
        each::<8>();
        each::<9>();
        each::<42>();
    }

    fn have_avx2() -> bool {
        Isa::Avx2.available()
    }

    /// Distance in units in the last place between two finite f64.
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |x: f64| {
            let b = x.to_bits() as i64;
            if b < 0 {
                i64::MIN - b
            } else {
                b
            }
        };
        key(a).abs_diff(key(b))
    }

    #[test]
    fn lane_sin_cos_within_ulps_of_libm() {
        if !have_avx2() {
            return;
        }
        // the joint ranges of the manifest arms are within +-2 pi (their half angles,
        // which the algorithms take, within +-pi); +-20 covers continuous joints
        let (mut worst_s, mut worst_c, mut worst_abs) = (0u64, 0u64, 0.0f64);
        let mut worst_unfused = 0.0f64;
        let mut x = -20.0;
        while x < 20.0 {
            let v = [x, x + 1e-3, -x * 0.5, x * 0.01];
            let (s, c) = make(v).sin_cos();
            let (s, c) = (lanes(s), lanes(c));
            for l in 0..4 {
                let (ls, lc) = v[l].sin_cos();
                // the lane kernel is the FMA kernels' scalar one, bit for bit, and
                // within rounding of the unfused f64 one of a build without FMA
                assert_eq!((s[l], c[l]), fma1::sin_cos(v[l]));
                let (us, uc) = crate::scalar::sin_cos_f64(v[l]);
                worst_unfused = worst_unfused.max((s[l] - us).abs()).max((c[l] - uc).abs());
                worst_abs = worst_abs.max((s[l] - ls).abs()).max((c[l] - lc).abs());
                // ulps where the value is not tiny (near a zero they measure the
                // argument's rounding, not the kernel's)
                if ls.abs() > 1e-3 {
                    worst_s = worst_s.max(ulps(s[l], ls));
                }
                if lc.abs() > 1e-3 {
                    worst_c = worst_c.max(ulps(c[l], lc));
                }
            }
            x += 0.000_917;
        }
        assert!(
            worst_s <= 2 && worst_c <= 2,
            "ulps sin {worst_s} cos {worst_c}"
        );
        assert!(worst_abs < 3e-16, "{worst_abs:e}");
        assert!(worst_unfused < 3e-16, "{worst_unfused:e}");
        // a lane out of the kernel's range, or not finite, takes libm's value; the
        // others keep the kernel's
        let (s, c) = make([0.5, 1e7, f64::NAN, -3.0]).sin_cos();
        let (s, c) = (lanes(s), lanes(c));
        assert_eq!(s[1], 1e7f64.sin());
        assert!(s[2].is_nan() && c[2].is_nan());
        assert_eq!((s[0], c[0]), fma1::sin_cos(0.5));
        assert_eq!((s[3], c[3]), fma1::sin_cos(-3.0));
        assert_eq!(c[1], 1e7f64.cos());
        // every entry of an array call, out-of-range lanes in two of its entries
        let x = [
            make([0.5, 1e7, f64::INFINITY, -3.0]),
            make([1.0, 2.0, 3.0, 4.0]),
            make([-8e5, 0.25, f64::NAN, 7.5]),
        ];
        let (s, c) = avx2::Lanes::sin_cos_array(x);
        for (i, v) in x.iter().enumerate() {
            let (v, s, c) = (lanes(*v), lanes(s[i]), lanes(c[i]));
            for l in 0..4 {
                let want = if v[l].abs() < 8e5 {
                    fma1::sin_cos(v[l])
                } else {
                    v[l].sin_cos()
                };
                assert_eq!(s[l].to_bits(), want.0.to_bits(), "sin, entry {i}, lane {l}");
                assert_eq!(c[l].to_bits(), want.1.to_bits(), "cos, entry {i}, lane {l}");
            }
        }
    }

    #[test]
    fn lanes_are_independent_and_round_as_f64() {
        if !have_avx2() {
            return;
        }
        let (a, b, c) = (
            [1.5, -2.0, 3.25, 1e-3],
            [0.5, 4.0, -1.0, 7.0],
            [2.0, -0.5, 0.125, 3.0],
        );
        let (va, vb, vc) = (make(a), make(b), make(c));
        let r = lanes((va * vb + vc) / vb - (-vc));
        let fused = lanes(va.mul_add(vb, vc));
        let root = lanes(vb.sqrt());
        let mut m = va;
        m += vb;
        m -= vc;
        m *= vb;
        let m = lanes(m);
        for l in 0..4 {
            assert_eq!(r[l], (a[l] * b[l] + c[l]) / b[l] - (-c[l]));
            assert_eq!(fused[l], a[l].mul_add(b[l], c[l]));
            assert_eq!(root[l].to_bits(), b[l].sqrt().to_bits());
            assert_eq!(m[l], ((a[l] + b[l]) - c[l]) * b[l]);
        }
        assert_eq!(lanes(avx2::Lanes::from_f64(2.5)), [2.5; 4]);
        // -0.0 keeps its sign, as f64 negation does
        assert_eq!(lanes(-make([0.0; 4]))[0].to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn gather_and_scatter_transpose_and_pad_a_tail() {
        // 3 rows of 2 into 4 lanes: the fourth lane repeats row 2
        let rows = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let v = gather_rows::<2, 4>(&rows);
        assert_eq!(v, [[1.0, 3.0, 5.0, 5.0], [2.0, 4.0, 6.0, 6.0]]);
        let mut back = [0.0; 6];
        scatter_rows(&v, &mut back);
        assert_eq!(back, rows);
        // a shorter block is written only where it has rows
        let mut short = [9.0; 2];
        scatter_rows(&v, &mut short);
        assert_eq!(short, [1.0, 2.0]);
        if have_avx2() {
            let g = avx2::gather::<2>(&rows);
            assert_eq!(lanes(g[1]), [2.0, 4.0, 6.0, 6.0]);
            let mut out = [0.0; 4];
            avx2::scatter(&g, &mut out);
            assert_eq!(out, [1.0, 2.0, 3.0, 4.0]);
        }
    }

    #[test]
    fn detect_names_an_available_isa() {
        let isa = Isa::detect();
        assert!(isa.available());
        assert!(Isa::Scalar.available());
        assert_eq!(Isa::current(), Isa::current());
        assert_eq!(Isa::parse("avx2"), Some(Isa::Avx2));
        assert_eq!(Isa::parse("sse"), None);
        if std::env::var_os("UDQ_ISA").is_none() && have_avx2() {
            assert_ne!(isa, Isa::Scalar, "this CPU has AVX2 and FMA");
        }
    }
}
