//! [`MjSim`]: one MuJoCo model + data pair, owned, `Send` but not `Sync`.

use std::cell::Cell;
use std::ffi::{CStr, CString};
use std::marker::PhantomData;
use std::os::raw::{c_int, c_long};
use std::path::Path;
use std::ptr::NonNull;
use std::sync::{Once, OnceLock};

use super::ffi;

/// The MuJoCo version this wrapper is written for, in MuJoCo's encoding (3.3.7 → 337).
pub const MUJOCO_VERSION: i32 = 337;

/// Errors from MuJoCo or from argument checks in this wrapper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MjError {
    /// Parsing or compiling a model failed; the text is MuJoCo's message, e.g.
    /// `XML Error: Schema violation: unrecognized element …`.
    #[error("MuJoCo could not load the model: {0}")]
    Load(String),
    /// MuJoCo raised `mju_error` during a call (the shim caught it instead of letting MuJoCo
    /// exit the process). The simulation state is invalid until [`MjSim::reset`].
    #[error("MuJoCo error: {0}")]
    Engine(String),
    /// A call that computes on the state was refused because an earlier [`MjError::Engine`]
    /// left the state invalid; call [`MjSim::reset`] (or [`MjSim::reset_keyframe`]) first.
    #[error("MuJoCo state is invalid after an earlier error; call reset() first")]
    NeedsReset,
    /// The library found at run time is not the version the shim was compiled against (337).
    #[error(
        "MuJoCo version mismatch: headers {header}, library {library}, expected {MUJOCO_VERSION}"
    )]
    Version {
        /// `mjVERSION_HEADER` of the headers the shim was compiled with.
        header: i32,
        /// `mj_version()` of the loaded library.
        library: i32,
    },
    /// An object id outside `0..count`.
    #[error("{kind:?} id {id} out of range (model has {count})")]
    BadId {
        /// Which kind of object was addressed.
        kind: ObjKind,
        /// The id passed in.
        id: usize,
        /// How many objects of that kind the model has.
        count: usize,
    },
    /// An argument this wrapper rejects before reaching MuJoCo (NaN, negative mass, …).
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// The Rust declarations and the compiled C shim disagree (a stale build).
    #[error("MuJoCo shim ABI mismatch: shim {shim}, Rust side {rust}")]
    Abi {
        /// `VTMJ_ABI` reported by the compiled shim.
        shim: i32,
        /// `VTMJ_ABI` the Rust declarations were written for.
        rust: i32,
    },
}

/// Kinds of named model objects (MuJoCo's `mjtObj`, the subset used here).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjKind {
    /// `mjOBJ_BODY`.
    Body,
    /// `mjOBJ_JOINT`.
    Joint,
    /// `mjOBJ_GEOM`.
    Geom,
    /// `mjOBJ_SITE`.
    Site,
    /// `mjOBJ_ACTUATOR`.
    Actuator,
    /// `mjOBJ_SENSOR`.
    Sensor,
    /// `mjOBJ_TENDON`.
    Tendon,
    /// `mjOBJ_CAMERA`.
    Camera,
    /// `mjOBJ_MESH`.
    Mesh,
    /// `mjOBJ_EQUALITY`.
    Equality,
    /// `mjOBJ_KEY` (keyframes).
    Key,
}

impl ObjKind {
    fn code(self) -> c_int {
        self as c_int
    }
    fn size_code(self) -> c_int {
        match self {
            ObjKind::Body => ffi::NBODY,
            ObjKind::Joint => ffi::NJNT,
            ObjKind::Geom => ffi::NGEOM,
            ObjKind::Site => ffi::NSITE,
            ObjKind::Actuator => ffi::NU,
            ObjKind::Sensor => ffi::NSENSOR,
            ObjKind::Tendon => ffi::NTENDON,
            ObjKind::Camera => ffi::NCAM,
            ObjKind::Mesh => ffi::NMESH,
            ObjKind::Equality => ffi::NEQ,
            ObjKind::Key => ffi::NKEY,
        }
    }
}

/// MuJoCo's warning kinds (`mjtWarning`), counted per [`MjSim`] since the last reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MjWarning {
    /// (Near) singular inertia matrix.
    Inertia = 0,
    /// Too many contacts for the arena.
    ContactFull = 1,
    /// Too many constraints for the arena.
    ConstraintFull = 2,
    /// Too many visual geoms.
    VisualGeomFull = 3,
    /// NaN/Inf/huge value in qpos (MuJoCo then resets the data).
    BadQpos = 4,
    /// NaN/Inf/huge value in qvel (MuJoCo then resets the data).
    BadQvel = 5,
    /// NaN/Inf/huge value in qacc (MuJoCo then resets the data).
    BadQacc = 6,
    /// NaN/Inf/huge value in ctrl (MuJoCo then zeroes ctrl).
    BadCtrl = 7,
}

/// Simulation state and derived arrays of `mjData` readable by [`MjSim::data_f64`].
/// Row-major; the row count is given in brackets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DataArray {
    /// Simulation time (1) \[s\].
    Time,
    /// Generalized positions (nq).
    Qpos,
    /// Generalized velocities (nv).
    Qvel,
    /// Actuator activations (na).
    Act,
    /// Actuator controls (nu).
    Ctrl,
    /// Applied generalized forces (nv).
    QfrcApplied,
    /// Applied Cartesian wrenches \[torque; force\] at body com (nbody × 6).
    XfrcApplied,
    /// Generalized accelerations (nv).
    Qacc,
    /// Coriolis + centrifugal + gravity (nv).
    QfrcBias,
    /// Passive forces: springs, damping, fluid (nv).
    QfrcPassive,
    /// Actuator forces in joint space (nv).
    QfrcActuator,
    /// Net unconstrained force (nv).
    QfrcSmooth,
    /// Constraint force (nv).
    QfrcConstraint,
    /// Actuator forces in actuator space (nu).
    ActuatorForce,
    /// Body frame positions (nbody × 3).
    Xpos,
    /// Body frame orientations, wxyz (nbody × 4).
    Xquat,
    /// Body frame orientations (nbody × 9).
    Xmat,
    /// Body com positions (nbody × 3).
    Xipos,
    /// Geom positions (ngeom × 3).
    GeomXpos,
    /// Geom orientations (ngeom × 9).
    GeomXmat,
    /// Site positions (nsite × 3).
    SiteXpos,
    /// Site orientations (nsite × 9).
    SiteXmat,
    /// Com-based velocities \[angular; linear\] (nbody × 6).
    Cvel,
    /// Sensor outputs (nsensordata).
    Sensordata,
    /// Mocap positions (nmocap × 3).
    MocapPos,
    /// Mocap orientations, wxyz (nmocap × 4).
    MocapQuat,
    /// Warm-start accelerations (nv).
    QaccWarmstart,
    /// Actuator lengths (nu).
    ActuatorLength,
    /// Actuator velocities (nu).
    ActuatorVelocity,
    /// Subtree centres of mass (nbody × 3).
    SubtreeCom,
    /// Constraint forces (nefc); changes size every step.
    EfcForce,
}

impl DataArray {
    fn code(self) -> c_int {
        use DataArray::*;
        match self {
            Time => ffi::D_TIME,
            Qpos => ffi::D_QPOS,
            Qvel => ffi::D_QVEL,
            Act => ffi::D_ACT,
            Ctrl => ffi::D_CTRL,
            QfrcApplied => ffi::D_QFRC_APPLIED,
            XfrcApplied => ffi::D_XFRC_APPLIED,
            Qacc => ffi::D_QACC,
            QfrcBias => ffi::D_QFRC_BIAS,
            QfrcPassive => ffi::D_QFRC_PASSIVE,
            QfrcActuator => ffi::D_QFRC_ACTUATOR,
            QfrcSmooth => ffi::D_QFRC_SMOOTH,
            QfrcConstraint => ffi::D_QFRC_CONSTRAINT,
            ActuatorForce => ffi::D_ACTUATOR_FORCE,
            Xpos => ffi::D_XPOS,
            Xquat => ffi::D_XQUAT,
            Xmat => ffi::D_XMAT,
            Xipos => ffi::D_XIPOS,
            GeomXpos => ffi::D_GEOM_XPOS,
            GeomXmat => ffi::D_GEOM_XMAT,
            SiteXpos => ffi::D_SITE_XPOS,
            SiteXmat => ffi::D_SITE_XMAT,
            Cvel => ffi::D_CVEL,
            Sensordata => ffi::D_SENSORDATA,
            MocapPos => ffi::D_MOCAP_POS,
            MocapQuat => ffi::D_MOCAP_QUAT,
            QaccWarmstart => ffi::D_QACC_WARMSTART,
            ActuatorLength => ffi::D_ACTUATOR_LENGTH,
            ActuatorVelocity => ffi::D_ACTUATOR_VELOCITY,
            SubtreeCom => ffi::D_SUBTREE_COM,
            EfcForce => ffi::D_EFC_FORCE,
        }
    }
}

/// Real-valued `mjModel` parameters readable by [`MjSim::model_f64`] and writable by
/// [`MjSim::model_f64_mut`]. Row-major; the row count is given in brackets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelArray {
    /// `opt.timestep` (1) \[s\].
    OptTimestep,
    /// `opt.gravity` (3) \[m/s²\].
    OptGravity,
    /// `opt.impratio` (1).
    OptImpratio,
    /// Body masses (nbody) \[kg\].
    BodyMass,
    /// Diagonal inertia in the body's inertial frame (nbody × 3) \[kg·m²\].
    BodyInertia,
    /// Com position in the body frame (nbody × 3) \[m\].
    BodyIpos,
    /// Inertial frame orientation in the body frame, wxyz (nbody × 4).
    BodyIquat,
    /// Geom friction (slide, spin, roll) (ngeom × 3).
    GeomFriction,
    /// Geom size parameters (ngeom × 3) \[m\]. Prefer [`MjSim::set_geom_size`], which keeps
    /// the bounding volumes consistent.
    GeomSize,
    /// Geom bounding-sphere radius (ngeom) \[m\].
    GeomRbound,
    /// Geom bounding box (center, half-size) in the geom frame (ngeom × 6) \[m\].
    GeomAabb,
    /// Geom solref (ngeom × 2).
    GeomSolref,
    /// Geom solimp (ngeom × 5).
    GeomSolimp,
    /// Geom contact margin (ngeom) \[m\].
    GeomMargin,
    /// Actuator force range (nu × 2).
    ActuatorForcerange,
    /// Actuator control range (nu × 2).
    ActuatorCtrlrange,
    /// Actuator gear (nu × 6).
    ActuatorGear,
    /// Dof armature (nv).
    DofArmature,
    /// Dof damping (nv).
    DofDamping,
    /// Dof friction loss (nv).
    DofFrictionloss,
    /// Joint range (njnt × 2).
    JntRange,
    /// Reference configuration (nq).
    Qpos0,
    /// Keyframe positions (nkey × nq).
    KeyQpos,
    /// Body position in the parent frame (nbody × 3) \[m\].
    BodyPos,
    /// Body orientation in the parent frame, wxyz (nbody × 4).
    BodyQuat,
    /// Geom position in the body frame (ngeom × 3) \[m\].
    GeomPos,
    /// Geom orientation in the body frame, wxyz (ngeom × 4).
    GeomQuat,
    /// Site position in the body frame (nsite × 3) \[m\].
    SitePos,
    /// Site orientation in the body frame, wxyz (nsite × 4).
    SiteQuat,
    /// Subtree masses, derived by [`MjSim::set_const`] (nbody) \[kg\].
    BodySubtreemass,
}

impl ModelArray {
    fn code(self) -> c_int {
        use ModelArray::*;
        match self {
            OptTimestep => ffi::M_OPT_TIMESTEP,
            OptGravity => ffi::M_OPT_GRAVITY,
            OptImpratio => ffi::M_OPT_IMPRATIO,
            BodyMass => ffi::M_BODY_MASS,
            BodyInertia => ffi::M_BODY_INERTIA,
            BodyIpos => ffi::M_BODY_IPOS,
            BodyIquat => ffi::M_BODY_IQUAT,
            GeomFriction => ffi::M_GEOM_FRICTION,
            GeomSize => ffi::M_GEOM_SIZE,
            GeomRbound => ffi::M_GEOM_RBOUND,
            GeomAabb => ffi::M_GEOM_AABB,
            GeomSolref => ffi::M_GEOM_SOLREF,
            GeomSolimp => ffi::M_GEOM_SOLIMP,
            GeomMargin => ffi::M_GEOM_MARGIN,
            ActuatorForcerange => ffi::M_ACTUATOR_FORCERANGE,
            ActuatorCtrlrange => ffi::M_ACTUATOR_CTRLRANGE,
            ActuatorGear => ffi::M_ACTUATOR_GEAR,
            DofArmature => ffi::M_DOF_ARMATURE,
            DofDamping => ffi::M_DOF_DAMPING,
            DofFrictionloss => ffi::M_DOF_FRICTIONLOSS,
            JntRange => ffi::M_JNT_RANGE,
            Qpos0 => ffi::M_QPOS0,
            KeyQpos => ffi::M_KEY_QPOS,
            BodyPos => ffi::M_BODY_POS,
            BodyQuat => ffi::M_BODY_QUAT,
            GeomPos => ffi::M_GEOM_POS,
            GeomQuat => ffi::M_GEOM_QUAT,
            SitePos => ffi::M_SITE_POS,
            SiteQuat => ffi::M_SITE_QUAT,
            BodySubtreemass => ffi::M_BODY_SUBTREEMASS,
        }
    }
}

/// Integer `mjModel` arrays readable by [`MjSim::model_i32`] (topology; read-only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ModelIntArray {
    /// Joint type, `mjtJoint`: 0 free, 1 ball, 2 slide, 3 hinge (njnt).
    JntType,
    /// Start address of each joint in qpos (njnt).
    JntQposadr,
    /// Start address of each joint in qvel (njnt).
    JntDofadr,
    /// Body of each joint (njnt).
    JntBodyid,
    /// Geom type, `mjtGeom`: 0 plane, 1 hfield, 2 sphere, 3 capsule, 4 ellipsoid, 5 cylinder,
    /// 6 box, 7 mesh, 8 sdf (ngeom).
    GeomType,
    /// Body of each geom (ngeom).
    GeomBodyid,
    /// Parent of each body (nbody; the world's parent is 0).
    BodyParentid,
    /// Root (child of the world) of each body's tree (nbody).
    BodyRootid,
    /// Body of each site (nsite).
    SiteBodyid,
    /// Actuator transmission target ids (nu × 2).
    ActuatorTrnid,
    /// Joint of each dof (nv).
    DofJntid,
    /// Body of each dof (nv).
    DofBodyid,
    /// Geom contype bitmask (ngeom).
    GeomContype,
    /// Geom conaffinity bitmask (ngeom).
    GeomConaffinity,
    /// Geom contact dimensionality (ngeom).
    GeomCondim,
    /// Number of joints of each body (nbody).
    BodyJntnum,
    /// First joint of each body, -1 if none (nbody).
    BodyJntadr,
    /// Actuator transmission type, `mjtTrn` (nu).
    ActuatorTrntype,
    /// Mocap index of each body, -1 if not mocap (nbody).
    BodyMocapid,
}

impl ModelIntArray {
    fn code(self) -> c_int {
        use ModelIntArray::*;
        match self {
            JntType => ffi::I_JNT_TYPE,
            JntQposadr => ffi::I_JNT_QPOSADR,
            JntDofadr => ffi::I_JNT_DOFADR,
            JntBodyid => ffi::I_JNT_BODYID,
            GeomType => ffi::I_GEOM_TYPE,
            GeomBodyid => ffi::I_GEOM_BODYID,
            BodyParentid => ffi::I_BODY_PARENTID,
            BodyRootid => ffi::I_BODY_ROOTID,
            SiteBodyid => ffi::I_SITE_BODYID,
            ActuatorTrnid => ffi::I_ACTUATOR_TRNID,
            DofJntid => ffi::I_DOF_JNTID,
            DofBodyid => ffi::I_DOF_BODYID,
            GeomContype => ffi::I_GEOM_CONTYPE,
            GeomConaffinity => ffi::I_GEOM_CONAFFINITY,
            GeomCondim => ffi::I_GEOM_CONDIM,
            BodyJntnum => ffi::I_BODY_JNTNUM,
            BodyJntadr => ffi::I_BODY_JNTADR,
            ActuatorTrntype => ffi::I_ACTUATOR_TRNTYPE,
            BodyMocapid => ffi::I_BODY_MOCAPID,
        }
    }
}

/// One active contact, as MuJoCo reports it after a forward pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MjContact {
    /// The two geom ids; the normal points from `geom[0]` to `geom[1]`.
    pub geom: [usize; 2],
    /// Contact point (midpoint between the surfaces), world frame \[m\].
    pub pos: [f64; 3],
    /// Contact frame, rows (normal, tangent 1, tangent 2) in world coordinates.
    pub frame: [f64; 9],
    /// Signed distance; negative means penetration \[m\].
    pub dist: f64,
    /// Contact dimensionality (1, 3, 4 or 6): the first `dim` entries of `force` are meaningful.
    pub dim: usize,
    /// `mj_contactForce`: \[normal, tangent 1, tangent 2, torsional, rolling 1, rolling 2\] in
    /// the contact frame \[N, N·m\]; the force that `geom[0]` exerts on `geom[1]`. Zero when the
    /// contact is excluded (`efc_address < 0`).
    pub force: [f64; 6],
    /// Mixed friction coefficients (tangent 1, tangent 2, spin, roll 1, roll 2).
    pub friction: [f64; 5],
    /// Index of the contact's first row in the constraint arrays; -1 when not included.
    pub efc_address: i32,
    /// MuJoCo's exclusion flag: 0 included, 1 in gap, 2 fused, 3 no dofs, 4 passive.
    pub exclude: i32,
}

impl MjContact {
    /// The contact normal (world), pointing from `geom[0]` to `geom[1]`.
    pub fn normal(&self) -> [f64; 3] {
        [self.frame[0], self.frame[1], self.frame[2]]
    }

    /// World-frame force on `geom[1]` from `geom[0]`: frameᵀ · force\[0..3\] \[N\]. The force on
    /// `geom[0]` is its negative.
    pub fn world_force_on_geom1(&self) -> [f64; 3] {
        let f = &self.force;
        let r = &self.frame;
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            *o = r[k] * f[0] + r[3 + k] * f[1] + r[6 + k] * f[2];
        }
        out
    }

    /// World-frame torsional + rolling moment on `geom[1]` from `geom[0]`: frameᵀ ·
    /// force\[3..6\] \[N·m\] (zero unless `dim` ≥ 4).
    pub fn world_torque_on_geom1(&self) -> [f64; 3] {
        let f = &self.force;
        let r = &self.frame;
        let mut out = [0.0; 3];
        for (k, o) in out.iter_mut().enumerate() {
            *o = r[k] * f[3] + r[3 + k] * f[4] + r[6 + k] * f[5];
        }
        out
    }
}

/// Contact force between two geoms, summed over all their contacts (see
/// [`MjSim::pair_force`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairForce {
    /// Net world-frame force on the second geom from the first \[N\].
    pub force: [f64; 3],
    /// Sum of the contact-frame normal components \[N\] (≥ 0).
    pub normal_sum: f64,
    /// Number of contacts between the two geoms (included or not).
    pub count: usize,
}

static INIT: Once = Once::new();
static STARTUP: OnceLock<Result<(), MjError>> = OnceLock::new();

/// Installs the error/warning handlers once per process (before any model exists, hence before
/// any thread can be inside MuJoCo), then checks versions and the shim ABI once.
fn init() -> Result<(), MjError> {
    INIT.call_once(|| {
        // SAFETY: assigns MuJoCo's two global handler pointers to functions defined in the shim.
        // `Once` guarantees this runs exactly once and happens-before every later call into
        // MuJoCo from any thread (all go through `init`), so no thread reads the pointers while
        // they are written.
        unsafe { ffi::vtmj_install_handlers() };
    });
    STARTUP
        .get_or_init(|| {
            // SAFETY: plain getters without arguments or side effects.
            let shim = unsafe { ffi::vtmj_abi() };
            if shim != ffi::ABI {
                return Err(MjError::Abi {
                    shim,
                    rust: ffi::ABI,
                });
            }
            let (header, library) = MjSim::version();
            if header != MUJOCO_VERSION || library != MUJOCO_VERSION {
                return Err(MjError::Version { header, library });
            }
            Ok(())
        })
        .clone()
}

/// Copies a NUL-terminated string owned by the shim or MuJoCo into a `String`.
///
/// # Safety
/// `p` must be NULL or point to a NUL-terminated string that stays valid during the call.
unsafe fn c_string(p: *const std::os::raw::c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// The message the shim recorded for the last failed call on this thread.
fn last_error() -> String {
    // SAFETY: returns a pointer to the shim's thread-local, always NUL-terminated buffer, read
    // on the same thread before any other shim call can overwrite it.
    unsafe { c_string(ffi::vtmj_last_error()) }
}

fn check_finite(what: &str, v: &[f64]) -> Result<(), MjError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(MjError::InvalidArgument(format!(
            "{what} must be finite, got {v:?}"
        )))
    }
}

fn check_nonneg(what: &str, v: &[f64]) -> Result<(), MjError> {
    check_finite(what, v)?;
    if v.iter().all(|x| *x >= 0.0) {
        Ok(())
    } else {
        Err(MjError::InvalidArgument(format!(
            "{what} must be >= 0, got {v:?}"
        )))
    }
}

/// One MuJoCo 3.3.7 model with its simulation data.
///
/// Owns an `mjModel` and an `mjData` (freed on drop). `Send`: it may move to another thread;
/// not `Sync`: one thread uses it at a time (MuJoCo's rule: one `mjData` per thread). Several
/// `MjSim`s run in parallel on different threads independently.
///
/// Quantities derived from the state (poses, contacts, Jacobians, mass matrix, bias forces) are
/// those of the last [`forward`](Self::forward), [`step`](Self::step) or
/// [`step1`](Self::step1). Note that [`step`](Self::step) computes them *before* integrating, so
/// afterwards `qpos` is one step ahead of `body_xpos`; call [`forward`](Self::forward) to
/// refresh them.
pub struct MjSim {
    ptr: NonNull<ffi::VtmjSim>,
    /// `Cell` makes the type `!Sync` explicitly (NonNull already is).
    _not_sync: PhantomData<Cell<()>>,
}

// SAFETY: the handle exclusively owns its mjModel and mjData; MuJoCo keeps no thread affinity
// for them, and the only process-global state the shim touches (the handler pointers) is set
// once in `init`. The shim's error buffer is thread-local and always read on the thread that
// made the failing call. So moving an MjSim to another thread is sound; sharing it is not,
// hence no `Sync`.
unsafe impl Send for MjSim {}

impl Drop for MjSim {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from vtmj_load_*, is uniquely owned, and is freed exactly once here.
        unsafe { ffi::vtmj_free(self.ptr.as_ptr()) };
    }
}

impl std::fmt::Debug for MjSim {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MjSim")
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .field("nbody", &self.nbody())
            .field("ngeom", &self.ngeom())
            .field("time", &self.time())
            .finish()
    }
}

impl MjSim {
    // ------------------------------------------------------------------ construction

    /// Parses and compiles an MJCF (or URDF) document held in a string. Relative asset paths
    /// (meshes) resolve against the current directory; use [`from_xml_file`](Self::from_xml_file)
    /// for files with assets. Errors (XML or compile) come back as [`MjError::Load`]; the process
    /// never exits.
    pub fn from_xml_str(xml: &str) -> Result<Self, MjError> {
        init()?;
        let c = CString::new(xml)
            .map_err(|_| MjError::InvalidArgument("XML contains a NUL byte".into()))?;
        // SAFETY: `c` is a valid NUL-terminated string for the duration of the call; the shim
        // copies what it needs and returns an owned handle or NULL.
        let p = unsafe { ffi::vtmj_load_xml_string(c.as_ptr()) };
        Self::from_raw(p)
    }

    /// Parses and compiles an MJCF or URDF file (MuJoCo picks the format from the root
    /// element); asset paths resolve against the file's folder.
    pub fn from_xml_file(path: impl AsRef<Path>) -> Result<Self, MjError> {
        use std::os::unix::ffi::OsStrExt;
        init()?;
        let path = path.as_ref();
        let c = CString::new(path.as_os_str().as_bytes())
            .map_err(|_| MjError::InvalidArgument("path contains a NUL byte".into()))?;
        // SAFETY: as in `from_xml_str`.
        let p = unsafe { ffi::vtmj_load_xml_file(c.as_ptr()) };
        Self::from_raw(p)
    }

    fn from_raw(p: *mut ffi::VtmjSim) -> Result<Self, MjError> {
        match NonNull::new(p) {
            Some(ptr) => Ok(MjSim {
                ptr,
                _not_sync: PhantomData,
            }),
            None => Err(MjError::Load(last_error())),
        }
    }

    /// `(mjVERSION_HEADER of the compiled shim, mj_version() of the loaded library)`; both are
    /// 337 for MuJoCo 3.3.7. Every constructor checks this once per process.
    pub fn version() -> (i32, i32) {
        // SAFETY: plain getters without arguments or side effects.
        unsafe { (ffi::vtmj_header_version(), ffi::vtmj_library_version()) }
    }

    /// MuJoCo's version string, e.g. `"3.3.7"`.
    pub fn version_string() -> String {
        // SAFETY: mj_versionString returns a pointer to a static NUL-terminated string.
        unsafe { c_string(ffi::vtmj_version_string()) }
    }

    /// Where the shim library and MuJoCo were found at build time:
    /// `(libvtlift_mjshim.so, MuJoCo folder)`.
    pub fn library_paths() -> (&'static str, &'static str) {
        (env!("VTLIFT_MJSHIM_PATH"), env!("VTLIFT_MUJOCO_DIR"))
    }

    /// The last MuJoCo warning text reported on the calling thread (any model), or `""`.
    /// Warnings are also printed to stderr as `MuJoCo warning: …`; none is written to a file.
    pub fn last_warning() -> String {
        // SAFETY: pointer to the shim's thread-local NUL-terminated buffer, read on this thread.
        unsafe { c_string(ffi::vtmj_last_warning()) }
    }

    /// How many MuJoCo warnings were reported on the calling thread so far (any model).
    pub fn thread_warning_counter() -> u64 {
        // SAFETY: plain thread-local getter.
        unsafe { ffi::vtmj_warning_counter() as u64 }
    }

    // ------------------------------------------------------------------ raw access helpers

    fn raw(&self) -> *mut ffi::VtmjSim {
        self.ptr.as_ptr()
    }

    fn size(&self, which: c_int) -> usize {
        // SAFETY: valid handle; vtmj_size only reads model/data counters.
        let n = unsafe { ffi::vtmj_size(self.raw(), which) };
        usize::try_from(n).unwrap_or(0)
    }

    fn poisoned(&self) -> bool {
        // SAFETY: valid handle; reads one int.
        unsafe { ffi::vtmj_poisoned(self.raw()) != 0 }
    }

    /// Maps a shim return code to a Result, reading the thread-local message on failure.
    fn check(&self, rc: c_int) -> Result<(), MjError> {
        if rc == 0 {
            Ok(())
        } else {
            Err(MjError::Engine(last_error()))
        }
    }

    fn guard(&self) -> Result<(), MjError> {
        if self.poisoned() {
            Err(MjError::NeedsReset)
        } else {
            Ok(())
        }
    }

    fn f64_raw(&self, field: c_int) -> (*mut f64, usize) {
        let mut len: c_long = 0;
        // SAFETY: valid handle and out-pointer; the shim returns a pointer into the model/data
        // buffers (or NULL with len 0) without touching them.
        let p = unsafe { ffi::vtmj_f64(self.raw(), field, &mut len) };
        (p, usize::try_from(len).unwrap_or(0))
    }

    fn f64s(&self, field: c_int) -> &[f64] {
        let (p, n) = self.f64_raw(field);
        if p.is_null() || n == 0 {
            return &[];
        }
        // SAFETY: the shim returned a non-NULL pointer to `n` initialized, aligned f64s inside
        // the mjModel/mjData allocation, which lives as long as `self`; mutation only happens
        // through `&mut self`, so no writer exists while this shared slice is alive.
        unsafe { std::slice::from_raw_parts(p, n) }
    }

    fn f64s_mut(&mut self, field: c_int) -> &mut [f64] {
        let (p, n) = self.f64_raw(field);
        if p.is_null() || n == 0 {
            return &mut [];
        }
        // SAFETY: as in `f64s`; `&mut self` makes this the only live reference into the array.
        unsafe { std::slice::from_raw_parts_mut(p, n) }
    }

    fn i32s(&self, field: c_int) -> &[i32] {
        let mut len: c_long = 0;
        // SAFETY: as in `f64_raw`.
        let p = unsafe { ffi::vtmj_i32(self.raw(), field, &mut len) };
        let n = usize::try_from(len).unwrap_or(0);
        if p.is_null() || n == 0 {
            return &[];
        }
        // SAFETY: as in `f64s` (these arrays are never written by this wrapper).
        unsafe { std::slice::from_raw_parts(p, n) }
    }

    fn u8s(&self, field: c_int) -> &[u8] {
        let mut len: c_long = 0;
        // SAFETY: as in `f64_raw`.
        let p = unsafe { ffi::vtmj_u8(self.raw(), field, &mut len) };
        let n = usize::try_from(len).unwrap_or(0);
        if p.is_null() || n == 0 {
            return &[];
        }
        // SAFETY: as in `f64s`.
        unsafe { std::slice::from_raw_parts(p, n) }
    }

    fn u8s_mut(&mut self, field: c_int) -> &mut [u8] {
        let mut len: c_long = 0;
        // SAFETY: as in `f64_raw`.
        let p = unsafe { ffi::vtmj_u8(self.raw(), field, &mut len) };
        let n = usize::try_from(len).unwrap_or(0);
        if p.is_null() || n == 0 {
            return &mut [];
        }
        // SAFETY: as in `f64s_mut`.
        unsafe { std::slice::from_raw_parts_mut(p, n) }
    }

    fn check_id(&self, kind: ObjKind, id: usize) -> Result<(), MjError> {
        let count = self.size(kind.size_code());
        if id < count {
            Ok(())
        } else {
            Err(MjError::BadId { kind, id, count })
        }
    }

    fn row<const N: usize>(
        &self,
        field: c_int,
        kind: ObjKind,
        id: usize,
    ) -> Result<[f64; N], MjError> {
        self.check_id(kind, id)?;
        let a = self.f64s(field);
        let s = a.get(N * id..N * id + N).ok_or(MjError::BadId {
            kind,
            id,
            count: a.len() / N,
        })?;
        let mut out = [0.0; N];
        out.copy_from_slice(s);
        Ok(out)
    }

    fn set_row(
        &mut self,
        field: c_int,
        kind: ObjKind,
        id: usize,
        v: &[f64],
    ) -> Result<(), MjError> {
        self.check_id(kind, id)?;
        let n = v.len();
        let a = self.f64s_mut(field);
        let count = a.len() / n.max(1);
        let s = a
            .get_mut(n * id..n * id + n)
            .ok_or(MjError::BadId { kind, id, count })?;
        s.copy_from_slice(v);
        Ok(())
    }

    // ------------------------------------------------------------------ stepping

    /// One `mj_step` (forward dynamics + Euler/RK4/implicit integration by `opt.integrator`).
    pub fn step(&mut self) -> Result<(), MjError> {
        self.step_n(1)
    }

    /// `n` consecutive `mj_step`s in one call into the shim.
    pub fn step_n(&mut self, n: usize) -> Result<(), MjError> {
        self.guard()?;
        let n = c_int::try_from(n)
            .map_err(|_| MjError::InvalidArgument(format!("step count {n} too large")))?;
        // SAFETY: valid handle, exclusive access via `&mut self`; mju_error is caught in the
        // shim and reported through the return code.
        let rc = unsafe { ffi::vtmj_step(self.raw(), n) };
        self.check(rc)
    }

    /// `mj_step1`: position/velocity-dependent computations (kinematics, mass matrix, bias
    /// forces, collision). robosuite's order per substep: `step1` → write `ctrl`/forces →
    /// [`step2`](Self::step2).
    pub fn step1(&mut self) -> Result<(), MjError> {
        self.guard()?;
        // SAFETY: as in `step_n`.
        let rc = unsafe { ffi::vtmj_step1(self.raw()) };
        self.check(rc)
    }

    /// `mj_step2`: control-dependent computations, constraint solve and integration.
    pub fn step2(&mut self) -> Result<(), MjError> {
        self.guard()?;
        // SAFETY: as in `step_n`.
        let rc = unsafe { ffi::vtmj_step2(self.raw()) };
        self.check(rc)
    }

    /// `mj_forward`: all derived quantities for the current state, without integrating.
    pub fn forward(&mut self) -> Result<(), MjError> {
        self.guard()?;
        // SAFETY: as in `step_n`.
        let rc = unsafe { ffi::vtmj_forward(self.raw()) };
        self.check(rc)
    }

    /// `mj_kinematics` + `mj_comPos` only: poses and com quantities (enough for Jacobians),
    /// cheaper than [`forward`](Self::forward).
    pub fn kinematics(&mut self) -> Result<(), MjError> {
        self.guard()?;
        // SAFETY: as in `step_n`.
        let rc = unsafe { ffi::vtmj_kinematics(self.raw()) };
        self.check(rc)
    }

    /// `mj_resetData`: state to `qpos0`, zero velocity/controls/forces, time 0, warnings
    /// cleared. Also clears the invalid state left by an [`MjError::Engine`].
    pub fn reset(&mut self) -> Result<(), MjError> {
        // SAFETY: valid handle, exclusive access.
        let rc = unsafe { ffi::vtmj_reset(self.raw()) };
        self.check(rc)
    }

    /// `mj_resetDataKeyframe` to keyframe `key`.
    pub fn reset_keyframe(&mut self, key: usize) -> Result<(), MjError> {
        self.check_id(ObjKind::Key, key)?;
        // SAFETY: valid handle, exclusive access; key checked above (and again in the shim).
        let rc = unsafe { ffi::vtmj_reset_keyframe(self.raw(), key as c_int) };
        self.check(rc)
    }

    /// `mj_setConst`: recompute the model's derived constants (subtree masses, `dof_invweight0`,
    /// spring/tendon lengths at `qpos0`, …) after changing masses, inertias or geometry. Call it
    /// once after a batch of parameter setters, before stepping. Uses the data as scratch.
    pub fn set_const(&mut self) -> Result<(), MjError> {
        self.guard()?;
        // SAFETY: valid handle, exclusive access to model and data.
        let rc = unsafe { ffi::vtmj_set_const(self.raw()) };
        self.check(rc)
    }

    /// Test hook for the error and warning paths: `mj_warning(d, warning, info)`. A `warning`
    /// outside `0..8` makes MuJoCo raise `mju_error("mj_warning: invalid warning type …")`,
    /// which comes back as [`MjError::Engine`]; valid ones are reported like any MuJoCo warning.
    pub fn raise_warning(&mut self, warning: i32, info: i32) -> Result<(), MjError> {
        self.guard()?;
        // SAFETY: valid handle; mju_error for a bad type is caught by the shim.
        let rc = unsafe { ffi::vtmj_raise_warning(self.raw(), warning, info) };
        self.check(rc)
    }

    /// Whether an earlier [`MjError::Engine`] left the state invalid (cleared by
    /// [`reset`](Self::reset)).
    pub fn needs_reset(&self) -> bool {
        self.poisoned()
    }

    /// How often `kind` was raised on this simulation since the last reset.
    pub fn warning_count(&self, kind: MjWarning) -> u32 {
        // SAFETY: valid handle; kind is in 0..mjNWARNING by construction.
        let n = unsafe { ffi::vtmj_warning_count(self.raw(), kind as c_int) };
        u32::try_from(n).unwrap_or(0)
    }

    // ------------------------------------------------------------------ sizes and time

    /// Simulation time \[s\].
    pub fn time(&self) -> f64 {
        self.f64s(ffi::D_TIME).first().copied().unwrap_or(0.0)
    }

    /// Sets the simulation time \[s\].
    pub fn set_time(&mut self, t: f64) {
        if let Some(x) = self.f64s_mut(ffi::D_TIME).first_mut() {
            *x = t;
        }
    }

    /// `opt.timestep` \[s\].
    pub fn timestep(&self) -> f64 {
        self.f64s(ffi::M_OPT_TIMESTEP)
            .first()
            .copied()
            .unwrap_or(0.0)
    }

    /// Same as [`timestep`](Self::timestep).
    pub fn opt_timestep(&self) -> f64 {
        self.timestep()
    }

    /// Sets `opt.timestep` \[s\] (finite, > 0).
    pub fn set_opt_timestep(&mut self, dt: f64) -> Result<(), MjError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(MjError::InvalidArgument(format!(
                "timestep must be > 0, got {dt}"
            )));
        }
        if let Some(x) = self.f64s_mut(ffi::M_OPT_TIMESTEP).first_mut() {
            *x = dt;
        }
        Ok(())
    }

    /// `opt.gravity` \[m/s²\].
    pub fn gravity(&self) -> [f64; 3] {
        let g = self.f64s(ffi::M_OPT_GRAVITY);
        [g[0], g[1], g[2]]
    }

    /// Sets `opt.gravity` \[m/s²\].
    pub fn set_gravity(&mut self, g: [f64; 3]) -> Result<(), MjError> {
        check_finite("gravity", &g)?;
        self.f64s_mut(ffi::M_OPT_GRAVITY).copy_from_slice(&g);
        Ok(())
    }

    /// Number of generalized coordinates.
    pub fn nq(&self) -> usize {
        self.size(ffi::NQ)
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.size(ffi::NV)
    }
    /// Number of actuators.
    pub fn nu(&self) -> usize {
        self.size(ffi::NU)
    }
    /// Number of actuator activation states.
    pub fn na(&self) -> usize {
        self.size(ffi::NA)
    }
    /// Number of bodies, including the world body 0.
    pub fn nbody(&self) -> usize {
        self.size(ffi::NBODY)
    }
    /// Number of geoms.
    pub fn ngeom(&self) -> usize {
        self.size(ffi::NGEOM)
    }
    /// Number of sites.
    pub fn nsite(&self) -> usize {
        self.size(ffi::NSITE)
    }
    /// Number of joints.
    pub fn njnt(&self) -> usize {
        self.size(ffi::NJNT)
    }
    /// Number of detected contacts at the last forward pass (0 while [`needs_reset`](Self::needs_reset)).
    pub fn ncon(&self) -> usize {
        self.size(ffi::NCON)
    }
    /// Number of constraint rows at the last forward pass.
    pub fn nefc(&self) -> usize {
        self.size(ffi::NEFC)
    }
    /// Number of keyframes.
    pub fn nkey(&self) -> usize {
        self.size(ffi::NKEY)
    }
    /// Number of mocap bodies.
    pub fn nmocap(&self) -> usize {
        self.size(ffi::NMOCAP)
    }
    /// Number of sensor outputs (length of `sensordata`).
    pub fn nsensordata(&self) -> usize {
        self.size(ffi::NSENSORDATA)
    }

    // ------------------------------------------------------------------ names

    /// Id of the named object, `None` if absent (or the name holds a NUL byte).
    pub fn name_to_id(&self, kind: ObjKind, name: &str) -> Option<usize> {
        let c = CString::new(name).ok()?;
        // SAFETY: valid handle and NUL-terminated name; mj_name2id only reads.
        let id = unsafe { ffi::vtmj_name2id(self.raw(), kind.code(), c.as_ptr()) };
        usize::try_from(id).ok()
    }

    /// Name of object `id`; `""` for unnamed objects (all URDF geoms) and ids out of range.
    pub fn id_to_name(&self, kind: ObjKind, id: usize) -> String {
        let Ok(id) = c_int::try_from(id) else {
            return String::new();
        };
        // SAFETY: the shim never returns NULL ("" instead) and the string lives in the model's
        // name buffer, which outlives this call.
        unsafe { c_string(ffi::vtmj_id2name(self.raw(), kind.code(), id)) }
    }

    // ------------------------------------------------------------------ state

    /// Generalized positions (nq).
    pub fn qpos(&self) -> &[f64] {
        self.f64s(ffi::D_QPOS)
    }
    /// Mutable generalized positions (nq).
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        self.f64s_mut(ffi::D_QPOS)
    }
    /// Generalized velocities (nv).
    pub fn qvel(&self) -> &[f64] {
        self.f64s(ffi::D_QVEL)
    }
    /// Mutable generalized velocities (nv).
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        self.f64s_mut(ffi::D_QVEL)
    }
    /// Generalized accelerations (nv) of the last forward pass.
    pub fn qacc(&self) -> &[f64] {
        self.f64s(ffi::D_QACC)
    }
    /// Actuator controls (nu).
    pub fn ctrl(&self) -> &[f64] {
        self.f64s(ffi::D_CTRL)
    }
    /// Mutable actuator controls (nu).
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        self.f64s_mut(ffi::D_CTRL)
    }
    /// Applied generalized forces (nv), kept across steps until changed.
    pub fn qfrc_applied(&self) -> &[f64] {
        self.f64s(ffi::D_QFRC_APPLIED)
    }
    /// Mutable applied generalized forces (nv).
    pub fn qfrc_applied_mut(&mut self) -> &mut [f64] {
        self.f64s_mut(ffi::D_QFRC_APPLIED)
    }
    /// Mutable applied Cartesian wrenches, `[torque; force]` per body at its com, world frame
    /// (nbody × 6).
    pub fn xfrc_applied_mut(&mut self) -> &mut [f64] {
        self.f64s_mut(ffi::D_XFRC_APPLIED)
    }
    /// Actuator activations (na).
    pub fn act(&self) -> &[f64] {
        self.f64s(ffi::D_ACT)
    }
    /// Coriolis, centrifugal and gravity forces (nv): the `qfrc_bias` an OSC adds.
    pub fn qfrc_bias(&self) -> &[f64] {
        self.f64s(ffi::D_QFRC_BIAS)
    }
    /// Actuator forces in actuator space (nu), after force limits.
    pub fn actuator_force(&self) -> &[f64] {
        self.f64s(ffi::D_ACTUATOR_FORCE)
    }
    /// Sensor outputs (nsensordata).
    pub fn sensordata(&self) -> &[f64] {
        self.f64s(ffi::D_SENSORDATA)
    }
    /// Mutable mocap body positions (nmocap × 3) \[m\].
    pub fn mocap_pos_mut(&mut self) -> &mut [f64] {
        self.f64s_mut(ffi::D_MOCAP_POS)
    }
    /// Mutable mocap body orientations, wxyz (nmocap × 4).
    pub fn mocap_quat_mut(&mut self) -> &mut [f64] {
        self.f64s_mut(ffi::D_MOCAP_QUAT)
    }

    /// Any `mjData` array listed in [`DataArray`] (read-only view).
    pub fn data_f64(&self, which: DataArray) -> &[f64] {
        self.f64s(which.code())
    }
    /// Any `mjData` array listed in [`DataArray`] (mutable). Writing derived quantities only
    /// affects what is read until the next forward pass.
    pub fn data_f64_mut(&mut self, which: DataArray) -> &mut [f64] {
        self.f64s_mut(which.code())
    }
    /// Any real `mjModel` array listed in [`ModelArray`].
    pub fn model_f64(&self, which: ModelArray) -> &[f64] {
        self.f64s(which.code())
    }
    /// Any real `mjModel` array listed in [`ModelArray`] (mutable). Call
    /// [`set_const`](Self::set_const) after changing inertial parameters.
    pub fn model_f64_mut(&mut self, which: ModelArray) -> &mut [f64] {
        self.f64s_mut(which.code())
    }
    /// Any integer `mjModel` array listed in [`ModelIntArray`].
    pub fn model_i32(&self, which: ModelIntArray) -> &[i32] {
        self.i32s(which.code())
    }

    fn int_at(&self, which: ModelIntArray, kind: ObjKind, id: usize) -> Result<i32, MjError> {
        self.check_id(kind, id)?;
        let a = self.model_i32(which);
        a.get(id).copied().ok_or(MjError::BadId {
            kind,
            id,
            count: a.len(),
        })
    }

    /// Start of joint `jnt` in `qpos`.
    pub fn jnt_qposadr(&self, jnt: usize) -> Result<usize, MjError> {
        self.int_at(ModelIntArray::JntQposadr, ObjKind::Joint, jnt)
            .map(|v| v as usize)
    }
    /// Start of joint `jnt` in `qvel`.
    pub fn jnt_dofadr(&self, jnt: usize) -> Result<usize, MjError> {
        self.int_at(ModelIntArray::JntDofadr, ObjKind::Joint, jnt)
            .map(|v| v as usize)
    }
    /// Joint type (`mjtJoint`): 0 free, 1 ball, 2 slide, 3 hinge.
    pub fn jnt_type(&self, jnt: usize) -> Result<i32, MjError> {
        self.int_at(ModelIntArray::JntType, ObjKind::Joint, jnt)
    }
    /// Body that owns geom `geom` (map unnamed URDF geoms to body names with this).
    pub fn geom_bodyid(&self, geom: usize) -> Result<usize, MjError> {
        self.int_at(ModelIntArray::GeomBodyid, ObjKind::Geom, geom)
            .map(|v| v as usize)
    }
    /// Body that owns site `site`.
    pub fn site_bodyid(&self, site: usize) -> Result<usize, MjError> {
        self.int_at(ModelIntArray::SiteBodyid, ObjKind::Site, site)
            .map(|v| v as usize)
    }
    /// Parent of body `body` (0 for children of the world and for the world itself).
    pub fn body_parentid(&self, body: usize) -> Result<usize, MjError> {
        self.int_at(ModelIntArray::BodyParentid, ObjKind::Body, body)
            .map(|v| v as usize)
    }

    // ------------------------------------------------------------------ kinematics

    /// Body frame origin, world \[m\].
    pub fn body_xpos(&self, body: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::D_XPOS, ObjKind::Body, body)
    }
    /// Body frame orientation, world, `[w, x, y, z]`.
    pub fn body_xquat(&self, body: usize) -> Result<[f64; 4], MjError> {
        self.row(ffi::D_XQUAT, ObjKind::Body, body)
    }
    /// Body frame orientation, world, row-major 3 × 3.
    pub fn body_xmat(&self, body: usize) -> Result<[f64; 9], MjError> {
        self.row(ffi::D_XMAT, ObjKind::Body, body)
    }
    /// Body centre of mass, world \[m\].
    pub fn body_xipos(&self, body: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::D_XIPOS, ObjKind::Body, body)
    }
    /// Geom centre, world \[m\].
    pub fn geom_xpos(&self, geom: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::D_GEOM_XPOS, ObjKind::Geom, geom)
    }
    /// Geom orientation, world, row-major 3 × 3.
    pub fn geom_xmat(&self, geom: usize) -> Result<[f64; 9], MjError> {
        self.row(ffi::D_GEOM_XMAT, ObjKind::Geom, geom)
    }
    /// Site position, world \[m\].
    pub fn site_xpos(&self, site: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::D_SITE_XPOS, ObjKind::Site, site)
    }
    /// Site orientation, world, row-major 3 × 3.
    pub fn site_xmat(&self, site: usize) -> Result<[f64; 9], MjError> {
        self.row(ffi::D_SITE_XMAT, ObjKind::Site, site)
    }
    /// `cvel`: the body's velocity in MuJoCo's com-based form `[angular; linear]` \[rad/s, m/s\]:
    /// world axes, the linear part being the velocity of the point at the subtree com of the
    /// body's root (not of the body origin; see [`object_velocity`](Self::object_velocity)).
    pub fn body_cvel(&self, body: usize) -> Result<[f64; 6], MjError> {
        self.row(ffi::D_CVEL, ObjKind::Body, body)
    }

    /// `mj_objectVelocity`: `[angular; linear]` velocity \[rad/s, m/s\] of a body frame
    /// (`ObjKind::Body`), geom or site, at its origin, in world axes (`local = false`) or the
    /// object's own axes.
    pub fn object_velocity(
        &self,
        kind: ObjKind,
        id: usize,
        local: bool,
    ) -> Result<[f64; 6], MjError> {
        self.guard()?;
        if !matches!(kind, ObjKind::Body | ObjKind::Geom | ObjKind::Site) {
            return Err(MjError::InvalidArgument(format!(
                "object_velocity of {kind:?}"
            )));
        }
        self.check_id(kind, id)?;
        let mut out = [0.0; 6];
        // SAFETY: valid handle, id checked, `out` has the 6 doubles mj_objectVelocity writes;
        // it only reads model and data.
        let rc = unsafe {
            ffi::vtmj_object_velocity(
                self.raw(),
                kind.code(),
                id as c_int,
                local as c_int,
                out.as_mut_ptr(),
            )
        };
        self.check(rc).map(|_| out)
    }

    // ------------------------------------------------------------------ contacts

    /// All contacts of the last forward pass, with `mj_contactForce` already applied.
    /// Flex contacts (a geom id of -1) are left out; vtlift scenes have no flex objects. Empty
    /// while [`needs_reset`](Self::needs_reset).
    pub fn contacts(&self) -> Vec<MjContact> {
        let n = self.ncon();
        let mut out = Vec::with_capacity(n);
        for i in 0..n {
            let mut ints = [0 as c_int; ffi::CONTACT_INTS];
            let mut d = [0.0f64; ffi::CONTACT_DBLS];
            // SAFETY: valid handle; the buffers hold exactly the 5 ints and 24 doubles the shim
            // writes; the shim checks `i` against ncon and only reads model/data.
            let rc = unsafe {
                ffi::vtmj_contact(self.raw(), i as c_int, ints.as_mut_ptr(), d.as_mut_ptr())
            };
            if rc != 0 || ints[0] < 0 || ints[1] < 0 {
                continue;
            }
            let mut c = MjContact {
                geom: [ints[0] as usize, ints[1] as usize],
                pos: [0.0; 3],
                frame: [0.0; 9],
                dist: d[12],
                dim: usize::try_from(ints[2]).unwrap_or(0),
                force: [0.0; 6],
                friction: [0.0; 5],
                efc_address: ints[3],
                exclude: ints[4],
            };
            c.pos.copy_from_slice(&d[0..3]);
            c.frame.copy_from_slice(&d[3..12]);
            c.friction.copy_from_slice(&d[13..18]);
            c.force.copy_from_slice(&d[18..24]);
            out.push(c);
        }
        out
    }

    /// Net contact force on `geom_b` from `geom_a` (world frame), summed over their contacts
    /// whichever order MuJoCo listed the pair in; `pair_force(b, a)` is its negative.
    pub fn pair_force(&self, geom_a: usize, geom_b: usize) -> PairForce {
        let mut p = PairForce::default();
        for c in self.contacts() {
            let sign = if c.geom == [geom_a, geom_b] {
                1.0
            } else if c.geom == [geom_b, geom_a] {
                -1.0
            } else {
                continue;
            };
            let f = c.world_force_on_geom1();
            for k in 0..3 {
                p.force[k] += sign * f[k];
            }
            p.normal_sum += c.force[0];
            p.count += 1;
        }
        p
    }

    // ------------------------------------------------------------------ dynamics

    /// `mj_fullM`: the joint-space inertia matrix (armature included) as a dense nv × nv
    /// row-major matrix, from the last forward pass / [`step1`](Self::step1).
    pub fn full_mass_matrix(&self) -> Result<Vec<f64>, MjError> {
        self.guard()?;
        let nv = self.nv();
        let mut m = vec![0.0; nv * nv];
        if nv == 0 {
            return Ok(m);
        }
        // SAFETY: valid handle; `m` holds nv*nv doubles, which is what mj_fullM writes; it only
        // reads the model and d->qM.
        let rc = unsafe { ffi::vtmj_full_m(self.raw(), m.as_mut_ptr()) };
        self.check(rc).map(|_| m)
    }

    /// `mj_mulM`: M · `vec` (nv) with the sparse inertia of the last forward pass.
    pub fn mul_mass_matrix(&self, vec: &[f64]) -> Result<Vec<f64>, MjError> {
        self.guard()?;
        let nv = self.nv();
        if vec.len() != nv {
            return Err(MjError::InvalidArgument(format!(
                "vector length {} != nv {nv}",
                vec.len()
            )));
        }
        let mut res = vec![0.0; nv];
        if nv == 0 {
            return Ok(res);
        }
        // SAFETY: valid handle; both buffers hold nv doubles; mj_mulM only reads model/data.
        let rc = unsafe { ffi::vtmj_mul_m(self.raw(), res.as_mut_ptr(), vec.as_ptr()) };
        self.check(rc).map(|_| res)
    }

    /// `mj_jacSite`: translational and rotational Jacobians of a site, each 3 × nv row-major,
    /// world frame, from the last forward pass / [`kinematics`](Self::kinematics).
    pub fn jac_site(&self, site: usize) -> Result<(Vec<f64>, Vec<f64>), MjError> {
        self.guard()?;
        self.check_id(ObjKind::Site, site)?;
        let nv = self.nv();
        let mut jacp = vec![0.0; 3 * nv];
        let mut jacr = vec![0.0; 3 * nv];
        if nv == 0 {
            return Ok((jacp, jacr));
        }
        // SAFETY: valid handle, site checked; both buffers hold 3*nv doubles as mj_jacSite
        // writes; it only reads model/data.
        let rc = unsafe {
            ffi::vtmj_jac_site(
                self.raw(),
                site as c_int,
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
            )
        };
        self.check(rc).map(|_| (jacp, jacr))
    }

    /// `mj_jacBody`: Jacobians of a body frame origin, each 3 × nv row-major, world frame.
    pub fn jac_body(&self, body: usize) -> Result<(Vec<f64>, Vec<f64>), MjError> {
        self.guard()?;
        self.check_id(ObjKind::Body, body)?;
        let nv = self.nv();
        let mut jacp = vec![0.0; 3 * nv];
        let mut jacr = vec![0.0; 3 * nv];
        if nv == 0 {
            return Ok((jacp, jacr));
        }
        // SAFETY: as in `jac_site`.
        let rc = unsafe {
            ffi::vtmj_jac_body(
                self.raw(),
                body as c_int,
                jacp.as_mut_ptr(),
                jacr.as_mut_ptr(),
            )
        };
        self.check(rc).map(|_| (jacp, jacr))
    }

    // ------------------------------------------------------------------ model parameters

    /// Body mass \[kg\].
    pub fn body_mass(&self, body: usize) -> Result<f64, MjError> {
        self.row::<1>(ffi::M_BODY_MASS, ObjKind::Body, body)
            .map(|v| v[0])
    }
    /// Sets a body's mass \[kg\] (finite, ≥ 0). Follow a batch of setters with
    /// [`set_const`](Self::set_const).
    pub fn set_body_mass(&mut self, body: usize, mass: f64) -> Result<(), MjError> {
        check_nonneg("body mass", &[mass])?;
        self.set_row(ffi::M_BODY_MASS, ObjKind::Body, body, &[mass])
    }
    /// Principal moments of inertia about the com, in the body's inertial frame \[kg·m²\].
    pub fn body_inertia(&self, body: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::M_BODY_INERTIA, ObjKind::Body, body)
    }
    /// Sets the principal moments of inertia \[kg·m²\] (finite, ≥ 0; the triangle inequality
    /// is the caller's business). Follow with [`set_const`](Self::set_const).
    pub fn set_body_inertia(&mut self, body: usize, inertia: [f64; 3]) -> Result<(), MjError> {
        check_nonneg("body inertia", &inertia)?;
        self.set_row(ffi::M_BODY_INERTIA, ObjKind::Body, body, &inertia)
    }
    /// Com position in the body frame \[m\].
    pub fn body_ipos(&self, body: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::M_BODY_IPOS, ObjKind::Body, body)
    }
    /// Sets the com position in the body frame \[m\]. Follow with [`set_const`](Self::set_const).
    pub fn set_body_ipos(&mut self, body: usize, ipos: [f64; 3]) -> Result<(), MjError> {
        check_finite("body ipos", &ipos)?;
        self.set_row(ffi::M_BODY_IPOS, ObjKind::Body, body, &ipos)
    }
    /// Geom friction `[slide, spin, roll]`.
    pub fn geom_friction(&self, geom: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::M_GEOM_FRICTION, ObjKind::Geom, geom)
    }
    /// Sets geom friction `[slide, spin, roll]` (finite, ≥ 0); pairs mix by element-wise max.
    pub fn set_geom_friction(&mut self, geom: usize, friction: [f64; 3]) -> Result<(), MjError> {
        check_nonneg("geom friction", &friction)?;
        self.set_row(ffi::M_GEOM_FRICTION, ObjKind::Geom, geom, &friction)
    }
    /// Geom size parameters \[m\] (meaning by type: box half-sizes, sphere radius, …).
    pub fn geom_size(&self, geom: usize) -> Result<[f64; 3], MjError> {
        self.row(ffi::M_GEOM_SIZE, ObjKind::Geom, geom)
    }
    /// Sets a primitive geom's size \[m\] (finite, ≥ 0) and updates its bounding sphere and box
    /// the way the compiler computes them. Mesh/hfield/sdf geoms are refused. The mid-phase
    /// bounding-volume tree of a body with several geoms is fixed at compile time, so grow a
    /// geom beyond its compiled size only on single-geom bodies (or compile at the largest size).
    pub fn set_geom_size(&mut self, geom: usize, size: [f64; 3]) -> Result<(), MjError> {
        check_nonneg("geom size", &size)?;
        self.check_id(ObjKind::Geom, geom)?;
        // SAFETY: valid handle with exclusive access; geom checked; `size` holds the 3 doubles
        // the shim reads. The shim writes only this geom's size/rbound/aabb.
        let rc = unsafe { ffi::vtmj_set_geom_size(self.raw(), geom as c_int, size.as_ptr()) };
        if rc == 0 {
            Ok(())
        } else {
            Err(MjError::InvalidArgument(last_error()))
        }
    }
    /// Actuator force range `(lo, hi)`; only enforced while the actuator is force-limited.
    pub fn actuator_forcerange(&self, act: usize) -> Result<(f64, f64), MjError> {
        self.row::<2>(ffi::M_ACTUATOR_FORCERANGE, ObjKind::Actuator, act)
            .map(|v| (v[0], v[1]))
    }
    /// Whether the actuator's force is clamped to its range.
    pub fn actuator_forcelimited(&self, act: usize) -> Result<bool, MjError> {
        self.check_id(ObjKind::Actuator, act)?;
        Ok(self
            .u8s(ffi::U8_ACTUATOR_FORCELIMITED)
            .get(act)
            .is_some_and(|v| *v != 0))
    }
    /// Sets the actuator force range \[N or N·m\] (lo ≤ hi, not NaN) and turns force limiting on.
    pub fn set_actuator_forcerange(&mut self, act: usize, lo: f64, hi: f64) -> Result<(), MjError> {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Err(MjError::InvalidArgument(format!(
                "force range needs lo <= hi, got ({lo}, {hi})"
            )));
        }
        self.set_row(
            ffi::M_ACTUATOR_FORCERANGE,
            ObjKind::Actuator,
            act,
            &[lo, hi],
        )?;
        if let Some(flag) = self.u8s_mut(ffi::U8_ACTUATOR_FORCELIMITED).get_mut(act) {
            *flag = 1;
        }
        Ok(())
    }
    /// Actuator control range `(lo, hi)`.
    pub fn actuator_ctrlrange(&self, act: usize) -> Result<(f64, f64), MjError> {
        self.row::<2>(ffi::M_ACTUATOR_CTRLRANGE, ObjKind::Actuator, act)
            .map(|v| (v[0], v[1]))
    }
}
