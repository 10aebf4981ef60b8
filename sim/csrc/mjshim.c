// vtlift's C shim over MuJoCo 3.3.7.
//
// Only opaque pointers, int, double and flat arrays of them cross into Rust, so no MuJoCo struct
// layout is mirrored on the Rust side: this file is compiled against the exact headers of the
// library it links (sim/build.rs), and the C compiler checks every field access.
//
// Errors: MuJoCo's default mju_error prints, appends to ./MUJOCO_LOG.TXT and calls exit(1). The
// shim installs a global mju_user_error handler that copies the message into a thread-local
// buffer and longjmps back to the shim entry point that is running on this thread (each entry
// that can reach mju_error arms a jmp_buf with setjmp). The jump only unwinds C frames of
// MuJoCo's engine, never a Rust frame; the entry point returns -1 (or NULL) and marks the
// simulation "poisoned": mjData's stack/arena markers may be mid-update, so every later call that
// computes on it is refused until vtmj_reset. (mj_compile never reaches this handler: the
// compiler installs its own thread-local handler and reports through mjs_getError.)
// An mju_error outside any armed entry point cannot be returned from, so it aborts.
//
// Warnings: a global mju_user_warning handler writes "MuJoCo warning: ..." to stderr and keeps
// the last message per thread, so nothing is written to the working directory.
//
// Threads: the handlers are process-global and installed once (Rust guards this with
// std::sync::Once before the first model is made); the jmp_buf and messages are thread-local,
// so each thread that owns its own vtmj_sim may run independently.

#include <math.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#if mjVERSION_HEADER != 337
#error "mjshim.c is written for MuJoCo 3.3.7 (mjVERSION_HEADER 337)"
#endif

// Bump when the meaning of any id or array layout below changes; Rust checks it.
#define VTMJ_ABI 1

// ----------------------------------------------------------------------------------------------
// error and warning plumbing

static _Thread_local jmp_buf* tl_env = NULL;
static _Thread_local char tl_error[1024];
static _Thread_local char tl_warning[1024];
static _Thread_local unsigned long tl_nwarning = 0;

static void vtmj_error_handler(const char* msg) {
  jmp_buf* env = tl_env;
  if (env) {
    snprintf(tl_error, sizeof tl_error, "%s", msg ? msg : "(null)");
    tl_env = NULL;
    longjmp(*env, 1);
  }
  fprintf(stderr, "vtlift mjshim: MuJoCo error outside a guarded call, aborting: %s\n",
          msg ? msg : "(null)");
  fflush(stderr);
  abort();
}

static void vtmj_warning_handler(const char* msg) {
  snprintf(tl_warning, sizeof tl_warning, "%s", msg ? msg : "(null)");
  tl_nwarning++;
  fprintf(stderr, "MuJoCo warning: %s\n", msg ? msg : "(null)");
}

static void set_error(const char* msg) {
  snprintf(tl_error, sizeof tl_error, "%s", msg);
}

// Arm the thread-local jump target for the rest of the calling function. On an mju_error the
// function continues at the `if` body: restore the previous target, then run ON_ERROR.
#define VTMJ_TRY(ON_ERROR)                                    \
  jmp_buf vtmj_env_;                                          \
  jmp_buf* volatile vtmj_prev_ = tl_env;                      \
  if (setjmp(vtmj_env_) != 0) {                               \
    tl_env = vtmj_prev_;                                      \
    ON_ERROR;                                                 \
  }                                                           \
  tl_env = &vtmj_env_

#define VTMJ_END() tl_env = vtmj_prev_

// ----------------------------------------------------------------------------------------------
// the simulation handle

typedef struct vtmj_sim {
  mjModel* m;
  mjData* d;
  int poisoned;
} vtmj_sim;

int vtmj_abi(void) { return VTMJ_ABI; }
int vtmj_header_version(void) { return mjVERSION_HEADER; }
int vtmj_library_version(void) { return mj_version(); }
const char* vtmj_version_string(void) { return mj_versionString(); }

void vtmj_install_handlers(void) {
  mju_user_error = vtmj_error_handler;
  mju_user_warning = vtmj_warning_handler;
}

const char* vtmj_last_error(void) { return tl_error; }
const char* vtmj_last_warning(void) { return tl_warning; }
unsigned long vtmj_warning_counter(void) { return tl_nwarning; }

static vtmj_sim* finish_load(mjSpec* spec, const char* parse_err) {
  mjModel* volatile m = NULL;
  mjData* volatile d = NULL;
  if (!spec) {
    set_error(parse_err[0] ? parse_err : "mj_parseXML failed without a message");
    return NULL;
  }
  VTMJ_TRY({
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
    mj_deleteSpec(spec);
    return NULL;
  });
  m = mj_compile(spec, NULL);
  if (!m) {
    const char* e = mjs_getError(spec);
    set_error(e && e[0] ? e : "mj_compile failed without a message");
    VTMJ_END();
    mj_deleteSpec(spec);
    return NULL;
  }
  if (mjs_isWarning(spec)) {
    const char* w = mjs_getError(spec);
    if (w && w[0]) vtmj_warning_handler(w);
  }
  d = mj_makeData(m);
  VTMJ_END();
  mj_deleteSpec(spec);
  if (!d) {
    mj_deleteModel(m);
    set_error("mj_makeData failed");
    return NULL;
  }
  vtmj_sim* s = (vtmj_sim*)calloc(1, sizeof(vtmj_sim));
  if (!s) {
    mj_deleteData(d);
    mj_deleteModel(m);
    set_error("out of memory allocating the simulation handle");
    return NULL;
  }
  s->m = m;
  s->d = d;
  s->poisoned = 0;
  return s;
}

// Parse + compile an MJCF (or URDF) document held in a string. NULL on failure, message in
// vtmj_last_error().
vtmj_sim* vtmj_load_xml_string(const char* xml) {
  char err[1024] = "";
  if (!xml) {
    set_error("NULL xml");
    return NULL;
  }
  mjSpec* spec = mj_parseXMLString(xml, NULL, err, (int)sizeof err);
  return finish_load(spec, err);
}

// Parse + compile an MJCF or URDF file (relative asset paths resolve against its folder).
vtmj_sim* vtmj_load_xml_file(const char* path) {
  char err[1024] = "";
  if (!path) {
    set_error("NULL path");
    return NULL;
  }
  mjSpec* spec = mj_parseXML(path, NULL, err, (int)sizeof err);
  return finish_load(spec, err);
}

void vtmj_free(vtmj_sim* s) {
  if (!s) return;
  if (s->d) mj_deleteData(s->d);
  if (s->m) mj_deleteModel(s->m);
  free(s);
}

int vtmj_poisoned(const vtmj_sim* s) { return s->poisoned; }

static int refuse_poisoned(const vtmj_sim* s) {
  if (s->poisoned) {
    set_error("simulation state is invalid after an earlier MuJoCo error; call reset first");
    return 1;
  }
  return 0;
}

// ----------------------------------------------------------------------------------------------
// stepping (0 = ok, -1 = error, message in vtmj_last_error)

#define VTMJ_GUARDED_CALL(S, CALL)         \
  if (refuse_poisoned(S)) return -1;       \
  VTMJ_TRY({                               \
    (S)->poisoned = 1;                     \
    return -1;                             \
  });                                      \
  CALL;                                    \
  VTMJ_END();                              \
  return 0

int vtmj_step(vtmj_sim* s, int n) {
  if (refuse_poisoned(s)) return -1;
  VTMJ_TRY({
    s->poisoned = 1;
    return -1;
  });
  for (int i = 0; i < n; i++) mj_step(s->m, s->d);
  VTMJ_END();
  return 0;
}

int vtmj_step1(vtmj_sim* s) { VTMJ_GUARDED_CALL(s, mj_step1(s->m, s->d)); }
int vtmj_step2(vtmj_sim* s) { VTMJ_GUARDED_CALL(s, mj_step2(s->m, s->d)); }
int vtmj_forward(vtmj_sim* s) { VTMJ_GUARDED_CALL(s, mj_forward(s->m, s->d)); }
int vtmj_kinematics(vtmj_sim* s) {
  VTMJ_GUARDED_CALL(s, (mj_kinematics(s->m, s->d), mj_comPos(s->m, s->d)));
}
int vtmj_set_const(vtmj_sim* s) { VTMJ_GUARDED_CALL(s, mj_setConst(s->m, s->d)); }

// Test hook: asks MuJoCo to record a warning of type `warning`; an id outside [0, mjNWARNING)
// makes mj_warning call mju_error("mj_warning: invalid warning type ..."), which exercises the
// error path deterministically. Valid ids go through MuJoCo's normal warning reporting.
int vtmj_raise_warning(vtmj_sim* s, int warning, int info) {
  VTMJ_GUARDED_CALL(s, mj_warning(s->d, warning, info));
}

int vtmj_reset(vtmj_sim* s) {
  VTMJ_TRY({
    s->poisoned = 1;
    return -1;
  });
  mj_resetData(s->m, s->d);
  VTMJ_END();
  s->poisoned = 0;
  return 0;
}

int vtmj_reset_keyframe(vtmj_sim* s, int key) {
  if (key < 0 || key >= s->m->nkey) {
    set_error("keyframe index out of range");
    return -1;
  }
  VTMJ_TRY({
    s->poisoned = 1;
    return -1;
  });
  mj_resetDataKeyframe(s->m, s->d, key);
  VTMJ_END();
  s->poisoned = 0;
  return 0;
}

// ----------------------------------------------------------------------------------------------
// sizes

enum {
  VTMJ_NQ = 0, VTMJ_NV, VTMJ_NU, VTMJ_NA, VTMJ_NBODY, VTMJ_NJNT, VTMJ_NGEOM, VTMJ_NSITE,
  VTMJ_NCON, VTMJ_NEFC, VTMJ_NKEY, VTMJ_NMOCAP, VTMJ_NSENSORDATA, VTMJ_NTENDON, VTMJ_NSENSOR,
  VTMJ_NCAM, VTMJ_NMESH, VTMJ_NEQ
};

int vtmj_size(const vtmj_sim* s, int which) {
  const mjModel* m = s->m;
  const mjData* d = s->d;
  switch (which) {
    case VTMJ_NQ: return m->nq;
    case VTMJ_NV: return m->nv;
    case VTMJ_NU: return m->nu;
    case VTMJ_NA: return m->na;
    case VTMJ_NBODY: return m->nbody;
    case VTMJ_NJNT: return m->njnt;
    case VTMJ_NGEOM: return m->ngeom;
    case VTMJ_NSITE: return m->nsite;
    case VTMJ_NCON: return s->poisoned ? 0 : d->ncon;
    case VTMJ_NEFC: return s->poisoned ? 0 : d->nefc;
    case VTMJ_NKEY: return m->nkey;
    case VTMJ_NMOCAP: return m->nmocap;
    case VTMJ_NSENSORDATA: return m->nsensordata;
    case VTMJ_NTENDON: return m->ntendon;
    case VTMJ_NSENSOR: return m->nsensor;
    case VTMJ_NCAM: return m->ncam;
    case VTMJ_NMESH: return m->nmesh;
    case VTMJ_NEQ: return m->neq;
    default: return -1;
  }
}

// ----------------------------------------------------------------------------------------------
// arrays: pointer to the first element and the total element count (rows x cols). The pointer
// stays valid until vtmj_free, except the arena-backed EFC_FORCE, valid until the next call that
// computes. NULL with *len = 0 for an unknown id or an empty array.

enum {
  // mjData
  VTMJ_D_TIME = 0, VTMJ_D_QPOS, VTMJ_D_QVEL, VTMJ_D_ACT, VTMJ_D_CTRL, VTMJ_D_QFRC_APPLIED,
  VTMJ_D_XFRC_APPLIED, VTMJ_D_QACC, VTMJ_D_QFRC_BIAS, VTMJ_D_QFRC_PASSIVE, VTMJ_D_QFRC_ACTUATOR,
  VTMJ_D_QFRC_SMOOTH, VTMJ_D_QFRC_CONSTRAINT, VTMJ_D_ACTUATOR_FORCE, VTMJ_D_XPOS, VTMJ_D_XQUAT,
  VTMJ_D_XMAT, VTMJ_D_XIPOS, VTMJ_D_GEOM_XPOS, VTMJ_D_GEOM_XMAT, VTMJ_D_SITE_XPOS,
  VTMJ_D_SITE_XMAT, VTMJ_D_CVEL, VTMJ_D_SENSORDATA, VTMJ_D_MOCAP_POS, VTMJ_D_MOCAP_QUAT,
  VTMJ_D_QACC_WARMSTART, VTMJ_D_ACTUATOR_LENGTH, VTMJ_D_ACTUATOR_VELOCITY, VTMJ_D_SUBTREE_COM,
  VTMJ_D_EFC_FORCE,
  // mjModel
  VTMJ_M_OPT_TIMESTEP = 100, VTMJ_M_OPT_GRAVITY, VTMJ_M_OPT_IMPRATIO, VTMJ_M_BODY_MASS,
  VTMJ_M_BODY_INERTIA, VTMJ_M_BODY_IPOS, VTMJ_M_BODY_IQUAT, VTMJ_M_GEOM_FRICTION,
  VTMJ_M_GEOM_SIZE, VTMJ_M_GEOM_RBOUND, VTMJ_M_GEOM_AABB, VTMJ_M_GEOM_SOLREF, VTMJ_M_GEOM_SOLIMP,
  VTMJ_M_GEOM_MARGIN, VTMJ_M_ACTUATOR_FORCERANGE, VTMJ_M_ACTUATOR_CTRLRANGE,
  VTMJ_M_ACTUATOR_GEAR, VTMJ_M_DOF_ARMATURE, VTMJ_M_DOF_DAMPING, VTMJ_M_DOF_FRICTIONLOSS,
  VTMJ_M_JNT_RANGE, VTMJ_M_QPOS0, VTMJ_M_KEY_QPOS, VTMJ_M_BODY_POS, VTMJ_M_BODY_QUAT,
  VTMJ_M_GEOM_POS, VTMJ_M_GEOM_QUAT, VTMJ_M_SITE_POS, VTMJ_M_SITE_QUAT,
  VTMJ_M_BODY_SUBTREEMASS
};

#define RET_ARR(PTR, N)          \
  do {                           \
    long n_ = (long)(N);         \
    *len = (PTR) ? n_ : 0;       \
    return (PTR) && n_ > 0 ? (PTR) : NULL; \
  } while (0)

double* vtmj_f64(vtmj_sim* s, int field, long* len) {
  mjModel* m = s->m;
  mjData* d = s->d;
  *len = 0;
  switch (field) {
    case VTMJ_D_TIME: RET_ARR(&d->time, 1);
    case VTMJ_D_QPOS: RET_ARR(d->qpos, m->nq);
    case VTMJ_D_QVEL: RET_ARR(d->qvel, m->nv);
    case VTMJ_D_ACT: RET_ARR(d->act, m->na);
    case VTMJ_D_CTRL: RET_ARR(d->ctrl, m->nu);
    case VTMJ_D_QFRC_APPLIED: RET_ARR(d->qfrc_applied, m->nv);
    case VTMJ_D_XFRC_APPLIED: RET_ARR(d->xfrc_applied, 6L * m->nbody);
    case VTMJ_D_QACC: RET_ARR(d->qacc, m->nv);
    case VTMJ_D_QFRC_BIAS: RET_ARR(d->qfrc_bias, m->nv);
    case VTMJ_D_QFRC_PASSIVE: RET_ARR(d->qfrc_passive, m->nv);
    case VTMJ_D_QFRC_ACTUATOR: RET_ARR(d->qfrc_actuator, m->nv);
    case VTMJ_D_QFRC_SMOOTH: RET_ARR(d->qfrc_smooth, m->nv);
    case VTMJ_D_QFRC_CONSTRAINT: RET_ARR(d->qfrc_constraint, m->nv);
    case VTMJ_D_ACTUATOR_FORCE: RET_ARR(d->actuator_force, m->nu);
    case VTMJ_D_XPOS: RET_ARR(d->xpos, 3L * m->nbody);
    case VTMJ_D_XQUAT: RET_ARR(d->xquat, 4L * m->nbody);
    case VTMJ_D_XMAT: RET_ARR(d->xmat, 9L * m->nbody);
    case VTMJ_D_XIPOS: RET_ARR(d->xipos, 3L * m->nbody);
    case VTMJ_D_GEOM_XPOS: RET_ARR(d->geom_xpos, 3L * m->ngeom);
    case VTMJ_D_GEOM_XMAT: RET_ARR(d->geom_xmat, 9L * m->ngeom);
    case VTMJ_D_SITE_XPOS: RET_ARR(d->site_xpos, 3L * m->nsite);
    case VTMJ_D_SITE_XMAT: RET_ARR(d->site_xmat, 9L * m->nsite);
    case VTMJ_D_CVEL: RET_ARR(d->cvel, 6L * m->nbody);
    case VTMJ_D_SENSORDATA: RET_ARR(d->sensordata, m->nsensordata);
    case VTMJ_D_MOCAP_POS: RET_ARR(d->mocap_pos, 3L * m->nmocap);
    case VTMJ_D_MOCAP_QUAT: RET_ARR(d->mocap_quat, 4L * m->nmocap);
    case VTMJ_D_QACC_WARMSTART: RET_ARR(d->qacc_warmstart, m->nv);
    case VTMJ_D_ACTUATOR_LENGTH: RET_ARR(d->actuator_length, m->nu);
    case VTMJ_D_ACTUATOR_VELOCITY: RET_ARR(d->actuator_velocity, m->nu);
    case VTMJ_D_SUBTREE_COM: RET_ARR(d->subtree_com, 3L * m->nbody);
    case VTMJ_D_EFC_FORCE:
      if (s->poisoned) return NULL;
      RET_ARR(d->efc_force, d->nefc);

    case VTMJ_M_OPT_TIMESTEP: RET_ARR(&m->opt.timestep, 1);
    case VTMJ_M_OPT_GRAVITY: RET_ARR(m->opt.gravity, 3);
    case VTMJ_M_OPT_IMPRATIO: RET_ARR(&m->opt.impratio, 1);
    case VTMJ_M_BODY_MASS: RET_ARR(m->body_mass, m->nbody);
    case VTMJ_M_BODY_INERTIA: RET_ARR(m->body_inertia, 3L * m->nbody);
    case VTMJ_M_BODY_IPOS: RET_ARR(m->body_ipos, 3L * m->nbody);
    case VTMJ_M_BODY_IQUAT: RET_ARR(m->body_iquat, 4L * m->nbody);
    case VTMJ_M_GEOM_FRICTION: RET_ARR(m->geom_friction, 3L * m->ngeom);
    case VTMJ_M_GEOM_SIZE: RET_ARR(m->geom_size, 3L * m->ngeom);
    case VTMJ_M_GEOM_RBOUND: RET_ARR(m->geom_rbound, m->ngeom);
    case VTMJ_M_GEOM_AABB: RET_ARR(m->geom_aabb, 6L * m->ngeom);
    case VTMJ_M_GEOM_SOLREF: RET_ARR(m->geom_solref, (long)mjNREF * m->ngeom);
    case VTMJ_M_GEOM_SOLIMP: RET_ARR(m->geom_solimp, (long)mjNIMP * m->ngeom);
    case VTMJ_M_GEOM_MARGIN: RET_ARR(m->geom_margin, m->ngeom);
    case VTMJ_M_ACTUATOR_FORCERANGE: RET_ARR(m->actuator_forcerange, 2L * m->nu);
    case VTMJ_M_ACTUATOR_CTRLRANGE: RET_ARR(m->actuator_ctrlrange, 2L * m->nu);
    case VTMJ_M_ACTUATOR_GEAR: RET_ARR(m->actuator_gear, 6L * m->nu);
    case VTMJ_M_DOF_ARMATURE: RET_ARR(m->dof_armature, m->nv);
    case VTMJ_M_DOF_DAMPING: RET_ARR(m->dof_damping, m->nv);
    case VTMJ_M_DOF_FRICTIONLOSS: RET_ARR(m->dof_frictionloss, m->nv);
    case VTMJ_M_JNT_RANGE: RET_ARR(m->jnt_range, 2L * m->njnt);
    case VTMJ_M_QPOS0: RET_ARR(m->qpos0, m->nq);
    case VTMJ_M_KEY_QPOS: RET_ARR(m->key_qpos, (long)m->nkey * m->nq);
    case VTMJ_M_BODY_POS: RET_ARR(m->body_pos, 3L * m->nbody);
    case VTMJ_M_BODY_QUAT: RET_ARR(m->body_quat, 4L * m->nbody);
    case VTMJ_M_GEOM_POS: RET_ARR(m->geom_pos, 3L * m->ngeom);
    case VTMJ_M_GEOM_QUAT: RET_ARR(m->geom_quat, 4L * m->ngeom);
    case VTMJ_M_SITE_POS: RET_ARR(m->site_pos, 3L * m->nsite);
    case VTMJ_M_SITE_QUAT: RET_ARR(m->site_quat, 4L * m->nsite);
    case VTMJ_M_BODY_SUBTREEMASS: RET_ARR(m->body_subtreemass, m->nbody);
    default: return NULL;
  }
}

enum {
  VTMJ_I_JNT_TYPE = 0, VTMJ_I_JNT_QPOSADR, VTMJ_I_JNT_DOFADR, VTMJ_I_JNT_BODYID,
  VTMJ_I_GEOM_TYPE, VTMJ_I_GEOM_BODYID, VTMJ_I_BODY_PARENTID, VTMJ_I_BODY_ROOTID,
  VTMJ_I_SITE_BODYID, VTMJ_I_ACTUATOR_TRNID, VTMJ_I_DOF_JNTID, VTMJ_I_DOF_BODYID,
  VTMJ_I_GEOM_CONTYPE, VTMJ_I_GEOM_CONAFFINITY, VTMJ_I_GEOM_CONDIM, VTMJ_I_BODY_JNTNUM,
  VTMJ_I_BODY_JNTADR, VTMJ_I_ACTUATOR_TRNTYPE, VTMJ_I_BODY_MOCAPID
};

int* vtmj_i32(vtmj_sim* s, int field, long* len) {
  mjModel* m = s->m;
  *len = 0;
  switch (field) {
    case VTMJ_I_JNT_TYPE: RET_ARR(m->jnt_type, m->njnt);
    case VTMJ_I_JNT_QPOSADR: RET_ARR(m->jnt_qposadr, m->njnt);
    case VTMJ_I_JNT_DOFADR: RET_ARR(m->jnt_dofadr, m->njnt);
    case VTMJ_I_JNT_BODYID: RET_ARR(m->jnt_bodyid, m->njnt);
    case VTMJ_I_GEOM_TYPE: RET_ARR(m->geom_type, m->ngeom);
    case VTMJ_I_GEOM_BODYID: RET_ARR(m->geom_bodyid, m->ngeom);
    case VTMJ_I_BODY_PARENTID: RET_ARR(m->body_parentid, m->nbody);
    case VTMJ_I_BODY_ROOTID: RET_ARR(m->body_rootid, m->nbody);
    case VTMJ_I_SITE_BODYID: RET_ARR(m->site_bodyid, m->nsite);
    case VTMJ_I_ACTUATOR_TRNID: RET_ARR(m->actuator_trnid, 2L * m->nu);
    case VTMJ_I_DOF_JNTID: RET_ARR(m->dof_jntid, m->nv);
    case VTMJ_I_DOF_BODYID: RET_ARR(m->dof_bodyid, m->nv);
    case VTMJ_I_GEOM_CONTYPE: RET_ARR(m->geom_contype, m->ngeom);
    case VTMJ_I_GEOM_CONAFFINITY: RET_ARR(m->geom_conaffinity, m->ngeom);
    case VTMJ_I_GEOM_CONDIM: RET_ARR(m->geom_condim, m->ngeom);
    case VTMJ_I_BODY_JNTNUM: RET_ARR(m->body_jntnum, m->nbody);
    case VTMJ_I_BODY_JNTADR: RET_ARR(m->body_jntadr, m->nbody);
    case VTMJ_I_ACTUATOR_TRNTYPE: RET_ARR(m->actuator_trntype, m->nu);
    case VTMJ_I_BODY_MOCAPID: RET_ARR(m->body_mocapid, m->nbody);
    default: return NULL;
  }
}

enum { VTMJ_U8_ACTUATOR_FORCELIMITED = 0, VTMJ_U8_ACTUATOR_CTRLLIMITED, VTMJ_U8_JNT_LIMITED };

unsigned char* vtmj_u8(vtmj_sim* s, int field, long* len) {
  mjModel* m = s->m;
  *len = 0;
  switch (field) {
    case VTMJ_U8_ACTUATOR_FORCELIMITED: RET_ARR(m->actuator_forcelimited, m->nu);
    case VTMJ_U8_ACTUATOR_CTRLLIMITED: RET_ARR(m->actuator_ctrllimited, m->nu);
    case VTMJ_U8_JNT_LIMITED: RET_ARR(m->jnt_limited, m->njnt);
    default: return NULL;
  }
}

int vtmj_warning_count(const vtmj_sim* s, int warning) {
  if (warning < 0 || warning >= mjNWARNING) return -1;
  return s->d->warning[warning].number;
}

// ----------------------------------------------------------------------------------------------
// names

static int obj_type(int kind) {
  switch (kind) {
    case 0: return mjOBJ_BODY;
    case 1: return mjOBJ_JOINT;
    case 2: return mjOBJ_GEOM;
    case 3: return mjOBJ_SITE;
    case 4: return mjOBJ_ACTUATOR;
    case 5: return mjOBJ_SENSOR;
    case 6: return mjOBJ_TENDON;
    case 7: return mjOBJ_CAMERA;
    case 8: return mjOBJ_MESH;
    case 9: return mjOBJ_EQUALITY;
    case 10: return mjOBJ_KEY;
    default: return -1;
  }
}

// -1 when not found or the kind is unknown.
int vtmj_name2id(const vtmj_sim* s, int kind, const char* name) {
  int t = obj_type(kind);
  if (t < 0 || !name) return -1;
  return mj_name2id(s->m, t, name);
}

// Never NULL: "" for an unnamed object, an unknown kind or an id out of range.
const char* vtmj_id2name(const vtmj_sim* s, int kind, int id) {
  int t = obj_type(kind);
  if (t < 0) return "";
  const char* n = mj_id2name(s->m, t, id);
  return n ? n : "";
}

// ----------------------------------------------------------------------------------------------
// contacts

// Contact i: ints[5] = {geom0, geom1, dim, efc_address, exclude};
// dbl[24] = {pos[3], frame[9], dist, friction[5], force[6]} where force = mj_contactForce
// (contact frame). Returns -1 when i is out of range or the state is poisoned.
int vtmj_contact(const vtmj_sim* s, int i, int* ints, double* dbl) {
  const mjData* d = s->d;
  if (s->poisoned || i < 0 || i >= d->ncon) return -1;
  const mjContact* c = d->contact + i;
  ints[0] = c->geom[0];
  ints[1] = c->geom[1];
  ints[2] = c->dim;
  ints[3] = c->efc_address;
  ints[4] = c->exclude;
  memcpy(dbl, c->pos, 3 * sizeof(double));
  memcpy(dbl + 3, c->frame, 9 * sizeof(double));
  dbl[12] = c->dist;
  memcpy(dbl + 13, c->friction, 5 * sizeof(double));
  mj_contactForce(s->m, d, i, dbl + 18);
  return 0;
}

// ----------------------------------------------------------------------------------------------
// dynamics and kinematics helpers (buffers sized by the caller from vtmj_size)

// dst: nv x nv, row-major dense copy of the joint-space inertia d->qM (armature included).
int vtmj_full_m(vtmj_sim* s, double* dst) {
  VTMJ_GUARDED_CALL(s, mj_fullM(s->m, dst, s->d->qM));
}

// res = M vec, both nv.
int vtmj_mul_m(vtmj_sim* s, double* res, const double* vec) {
  VTMJ_GUARDED_CALL(s, mj_mulM(s->m, s->d, res, vec));
}

// jacp, jacr: 3 x nv row-major (either may be NULL).
int vtmj_jac_site(vtmj_sim* s, int site, double* jacp, double* jacr) {
  if (site < 0 || site >= s->m->nsite) {
    set_error("site id out of range");
    return -1;
  }
  VTMJ_GUARDED_CALL(s, mj_jacSite(s->m, s->d, jacp, jacr, site));
}

int vtmj_jac_body(vtmj_sim* s, int body, double* jacp, double* jacr) {
  if (body < 0 || body >= s->m->nbody) {
    set_error("body id out of range");
    return -1;
  }
  VTMJ_GUARDED_CALL(s, mj_jacBody(s->m, s->d, jacp, jacr, body));
}

// 6-vector [angular, linear] velocity of object (kind as vtmj_name2id: body 0 means the body
// frame via mjOBJ_XBODY, site 3, geom 2), in world orientation (local = 0) or the object frame.
int vtmj_object_velocity(vtmj_sim* s, int kind, int id, int local, double* res) {
  int t;
  int n;
  switch (kind) {
    case 0: t = mjOBJ_XBODY; n = s->m->nbody; break;
    case 2: t = mjOBJ_GEOM; n = s->m->ngeom; break;
    case 3: t = mjOBJ_SITE; n = s->m->nsite; break;
    default: set_error("object velocity: kind must be body, geom or site"); return -1;
  }
  if (id < 0 || id >= n) {
    set_error("object id out of range");
    return -1;
  }
  VTMJ_GUARDED_CALL(s, mj_objectVelocity(s->m, s->d, t, id, res, local));
}

// Keeps geom_rbound / geom_aabb consistent with a new primitive geom size, as the compiler
// computes them (geom frame, centred); returns -1 for non-primitive geoms (mesh, hfield, sdf).
// A body's mid-phase BVH (m->bvh_aabb) is built at compile time and is not updated here.
int vtmj_set_geom_size(vtmj_sim* s, int g, const double* size) {
  mjModel* m = s->m;
  if (g < 0 || g >= m->ngeom) {
    set_error("geom id out of range");
    return -1;
  }
  const double a = size[0], b = size[1], c = size[2];
  double rbound;
  double half[3];
  switch (m->geom_type[g]) {
    case mjGEOM_PLANE:
      // Plane size is only used for rendering; collision treats it as infinite.
      memcpy(m->geom_size + 3 * g, size, 3 * sizeof(double));
      return 0;
    case mjGEOM_SPHERE: rbound = a; half[0] = half[1] = half[2] = a; break;
    case mjGEOM_CAPSULE: rbound = a + b; half[0] = half[1] = a; half[2] = a + b; break;
    case mjGEOM_CYLINDER:
      rbound = sqrt(a * a + b * b); half[0] = half[1] = a; half[2] = b; break;
    case mjGEOM_ELLIPSOID:
      rbound = a > b ? (a > c ? a : c) : (b > c ? b : c);
      half[0] = a; half[1] = b; half[2] = c; break;
    case mjGEOM_BOX:
      rbound = sqrt(a * a + b * b + c * c); half[0] = a; half[1] = b; half[2] = c; break;
    default:
      set_error("geom size can only be changed for primitive geoms (not mesh, hfield, sdf)");
      return -1;
  }
  memcpy(m->geom_size + 3 * g, size, 3 * sizeof(double));
  m->geom_rbound[g] = rbound;
  double* aabb = m->geom_aabb + 6 * g;
  aabb[0] = aabb[1] = aabb[2] = 0.0;
  memcpy(aabb + 3, half, 3 * sizeof(double));
  return 0;
}
