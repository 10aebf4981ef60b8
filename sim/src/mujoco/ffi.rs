//! Raw declarations of the C shim `sim/csrc/mjshim.c` (crate-private).
//!
//! Only opaque pointers, `c_int`, `c_long`, `f64` and flat arrays of them cross this boundary;
//! no MuJoCo struct layout is mirrored here. The numeric ids below must match the `enum`s in
//! `mjshim.c`; [`ABI`] is bumped there whenever they change and checked at start-up.
#![allow(dead_code)]

use std::os::raw::{c_char, c_int, c_long, c_uchar, c_ulong};

/// Shim ABI revision this file matches (`VTMJ_ABI` in mjshim.c).
pub(crate) const ABI: c_int = 1;

/// Opaque handle: `{ mjModel*, mjData*, poisoned }` owned by the shim.
#[repr(C)]
pub(crate) struct VtmjSim {
    _private: [u8; 0],
}

// Sizes (`vtmj_size`).
pub(crate) const NQ: c_int = 0;
pub(crate) const NV: c_int = 1;
pub(crate) const NU: c_int = 2;
pub(crate) const NA: c_int = 3;
pub(crate) const NBODY: c_int = 4;
pub(crate) const NJNT: c_int = 5;
pub(crate) const NGEOM: c_int = 6;
pub(crate) const NSITE: c_int = 7;
pub(crate) const NCON: c_int = 8;
pub(crate) const NEFC: c_int = 9;
pub(crate) const NKEY: c_int = 10;
pub(crate) const NMOCAP: c_int = 11;
pub(crate) const NSENSORDATA: c_int = 12;
pub(crate) const NTENDON: c_int = 13;
pub(crate) const NSENSOR: c_int = 14;
pub(crate) const NCAM: c_int = 15;
pub(crate) const NMESH: c_int = 16;
pub(crate) const NEQ: c_int = 17;

// f64 arrays (`vtmj_f64`): mjData.
pub(crate) const D_TIME: c_int = 0;
pub(crate) const D_QPOS: c_int = 1;
pub(crate) const D_QVEL: c_int = 2;
pub(crate) const D_ACT: c_int = 3;
pub(crate) const D_CTRL: c_int = 4;
pub(crate) const D_QFRC_APPLIED: c_int = 5;
pub(crate) const D_XFRC_APPLIED: c_int = 6;
pub(crate) const D_QACC: c_int = 7;
pub(crate) const D_QFRC_BIAS: c_int = 8;
pub(crate) const D_QFRC_PASSIVE: c_int = 9;
pub(crate) const D_QFRC_ACTUATOR: c_int = 10;
pub(crate) const D_QFRC_SMOOTH: c_int = 11;
pub(crate) const D_QFRC_CONSTRAINT: c_int = 12;
pub(crate) const D_ACTUATOR_FORCE: c_int = 13;
pub(crate) const D_XPOS: c_int = 14;
pub(crate) const D_XQUAT: c_int = 15;
pub(crate) const D_XMAT: c_int = 16;
pub(crate) const D_XIPOS: c_int = 17;
pub(crate) const D_GEOM_XPOS: c_int = 18;
pub(crate) const D_GEOM_XMAT: c_int = 19;
pub(crate) const D_SITE_XPOS: c_int = 20;
pub(crate) const D_SITE_XMAT: c_int = 21;
pub(crate) const D_CVEL: c_int = 22;
pub(crate) const D_SENSORDATA: c_int = 23;
pub(crate) const D_MOCAP_POS: c_int = 24;
pub(crate) const D_MOCAP_QUAT: c_int = 25;
pub(crate) const D_QACC_WARMSTART: c_int = 26;
pub(crate) const D_ACTUATOR_LENGTH: c_int = 27;
pub(crate) const D_ACTUATOR_VELOCITY: c_int = 28;
pub(crate) const D_SUBTREE_COM: c_int = 29;
pub(crate) const D_EFC_FORCE: c_int = 30;

// f64 arrays: mjModel.
pub(crate) const M_OPT_TIMESTEP: c_int = 100;
pub(crate) const M_OPT_GRAVITY: c_int = 101;
pub(crate) const M_OPT_IMPRATIO: c_int = 102;
pub(crate) const M_BODY_MASS: c_int = 103;
pub(crate) const M_BODY_INERTIA: c_int = 104;
pub(crate) const M_BODY_IPOS: c_int = 105;
pub(crate) const M_BODY_IQUAT: c_int = 106;
pub(crate) const M_GEOM_FRICTION: c_int = 107;
pub(crate) const M_GEOM_SIZE: c_int = 108;
pub(crate) const M_GEOM_RBOUND: c_int = 109;
pub(crate) const M_GEOM_AABB: c_int = 110;
pub(crate) const M_GEOM_SOLREF: c_int = 111;
pub(crate) const M_GEOM_SOLIMP: c_int = 112;
pub(crate) const M_GEOM_MARGIN: c_int = 113;
pub(crate) const M_ACTUATOR_FORCERANGE: c_int = 114;
pub(crate) const M_ACTUATOR_CTRLRANGE: c_int = 115;
pub(crate) const M_ACTUATOR_GEAR: c_int = 116;
pub(crate) const M_DOF_ARMATURE: c_int = 117;
pub(crate) const M_DOF_DAMPING: c_int = 118;
pub(crate) const M_DOF_FRICTIONLOSS: c_int = 119;
pub(crate) const M_JNT_RANGE: c_int = 120;
pub(crate) const M_QPOS0: c_int = 121;
pub(crate) const M_KEY_QPOS: c_int = 122;
pub(crate) const M_BODY_POS: c_int = 123;
pub(crate) const M_BODY_QUAT: c_int = 124;
pub(crate) const M_GEOM_POS: c_int = 125;
pub(crate) const M_GEOM_QUAT: c_int = 126;
pub(crate) const M_SITE_POS: c_int = 127;
pub(crate) const M_SITE_QUAT: c_int = 128;
pub(crate) const M_BODY_SUBTREEMASS: c_int = 129;

// i32 arrays (`vtmj_i32`), all mjModel.
pub(crate) const I_JNT_TYPE: c_int = 0;
pub(crate) const I_JNT_QPOSADR: c_int = 1;
pub(crate) const I_JNT_DOFADR: c_int = 2;
pub(crate) const I_JNT_BODYID: c_int = 3;
pub(crate) const I_GEOM_TYPE: c_int = 4;
pub(crate) const I_GEOM_BODYID: c_int = 5;
pub(crate) const I_BODY_PARENTID: c_int = 6;
pub(crate) const I_BODY_ROOTID: c_int = 7;
pub(crate) const I_SITE_BODYID: c_int = 8;
pub(crate) const I_ACTUATOR_TRNID: c_int = 9;
pub(crate) const I_DOF_JNTID: c_int = 10;
pub(crate) const I_DOF_BODYID: c_int = 11;
pub(crate) const I_GEOM_CONTYPE: c_int = 12;
pub(crate) const I_GEOM_CONAFFINITY: c_int = 13;
pub(crate) const I_GEOM_CONDIM: c_int = 14;
pub(crate) const I_BODY_JNTNUM: c_int = 15;
pub(crate) const I_BODY_JNTADR: c_int = 16;
pub(crate) const I_ACTUATOR_TRNTYPE: c_int = 17;
pub(crate) const I_BODY_MOCAPID: c_int = 18;

// u8 arrays (`vtmj_u8`), all mjModel.
pub(crate) const U8_ACTUATOR_FORCELIMITED: c_int = 0;
pub(crate) const U8_ACTUATOR_CTRLLIMITED: c_int = 1;
pub(crate) const U8_JNT_LIMITED: c_int = 2;

/// `vtmj_contact` output: ints `{geom0, geom1, dim, efc_address, exclude}`.
pub(crate) const CONTACT_INTS: usize = 5;
/// `vtmj_contact` output: doubles `{pos[3], frame[9], dist, friction[5], force[6]}`.
pub(crate) const CONTACT_DBLS: usize = 24;

extern "C" {
    pub(crate) fn vtmj_abi() -> c_int;
    pub(crate) fn vtmj_header_version() -> c_int;
    pub(crate) fn vtmj_library_version() -> c_int;
    pub(crate) fn vtmj_version_string() -> *const c_char;
    pub(crate) fn vtmj_install_handlers();
    pub(crate) fn vtmj_last_error() -> *const c_char;
    pub(crate) fn vtmj_last_warning() -> *const c_char;
    pub(crate) fn vtmj_warning_counter() -> c_ulong;

    pub(crate) fn vtmj_load_xml_string(xml: *const c_char) -> *mut VtmjSim;
    pub(crate) fn vtmj_load_xml_file(path: *const c_char) -> *mut VtmjSim;
    pub(crate) fn vtmj_free(s: *mut VtmjSim);
    pub(crate) fn vtmj_poisoned(s: *const VtmjSim) -> c_int;

    pub(crate) fn vtmj_step(s: *mut VtmjSim, n: c_int) -> c_int;
    pub(crate) fn vtmj_step1(s: *mut VtmjSim) -> c_int;
    pub(crate) fn vtmj_step2(s: *mut VtmjSim) -> c_int;
    pub(crate) fn vtmj_forward(s: *mut VtmjSim) -> c_int;
    pub(crate) fn vtmj_kinematics(s: *mut VtmjSim) -> c_int;
    pub(crate) fn vtmj_set_const(s: *mut VtmjSim) -> c_int;
    pub(crate) fn vtmj_raise_warning(s: *mut VtmjSim, warning: c_int, info: c_int) -> c_int;
    pub(crate) fn vtmj_reset(s: *mut VtmjSim) -> c_int;
    pub(crate) fn vtmj_reset_keyframe(s: *mut VtmjSim, key: c_int) -> c_int;

    pub(crate) fn vtmj_size(s: *const VtmjSim, which: c_int) -> c_int;
    pub(crate) fn vtmj_f64(s: *mut VtmjSim, field: c_int, len: *mut c_long) -> *mut f64;
    pub(crate) fn vtmj_i32(s: *mut VtmjSim, field: c_int, len: *mut c_long) -> *mut c_int;
    pub(crate) fn vtmj_u8(s: *mut VtmjSim, field: c_int, len: *mut c_long) -> *mut c_uchar;
    pub(crate) fn vtmj_warning_count(s: *const VtmjSim, warning: c_int) -> c_int;

    pub(crate) fn vtmj_name2id(s: *const VtmjSim, kind: c_int, name: *const c_char) -> c_int;
    pub(crate) fn vtmj_id2name(s: *const VtmjSim, kind: c_int, id: c_int) -> *const c_char;

    pub(crate) fn vtmj_contact(
        s: *const VtmjSim,
        i: c_int,
        ints: *mut c_int,
        dbl: *mut f64,
    ) -> c_int;

    pub(crate) fn vtmj_full_m(s: *mut VtmjSim, dst: *mut f64) -> c_int;
    pub(crate) fn vtmj_mul_m(s: *mut VtmjSim, res: *mut f64, vec: *const f64) -> c_int;
    pub(crate) fn vtmj_jac_site(
        s: *mut VtmjSim,
        site: c_int,
        jacp: *mut f64,
        jacr: *mut f64,
    ) -> c_int;
    pub(crate) fn vtmj_jac_body(
        s: *mut VtmjSim,
        body: c_int,
        jacp: *mut f64,
        jacr: *mut f64,
    ) -> c_int;
    pub(crate) fn vtmj_object_velocity(
        s: *mut VtmjSim,
        kind: c_int,
        id: c_int,
        local: c_int,
        res: *mut f64,
    ) -> c_int;
    pub(crate) fn vtmj_set_geom_size(s: *mut VtmjSim, geom: c_int, size: *const f64) -> c_int;
}
