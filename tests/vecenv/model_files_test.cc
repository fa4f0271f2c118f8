// Checks that the project's own MJCF files (vecenv/assets/*.xml) compile under MuJoCo 2.2.2 to
// the same physical model as gym's reference files (see shared/ENVS.md): every size, option and
// simulation array is compared, reals to a relative tolerance of 1e-12, integers exactly.
//
// Compile definitions: BSAC_ASSET_DIR (our assets) and BSAC_REFERENCE_DIR (gym's files).

#include <mujoco/mjxmacro.h>
#include <mujoco/mujoco.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef BSAC_ASSET_DIR
#error "BSAC_ASSET_DIR must be defined as the path of the project's vecenv/assets folder"
#endif
#ifndef BSAC_REFERENCE_DIR
#error "BSAC_REFERENCE_DIR must be defined as the path of the gym reference assets folder"
#endif

namespace {

constexpr double kRelTolerance = 1e-12;
constexpr std::size_t kMaxReportedDifferences = 50;
constexpr const char* kAssetDir = BSAC_ASSET_DIR;
constexpr const char* kReferenceDir = BSAC_REFERENCE_DIR;

// ---------------------------------------------------------------------------------------------
// MuJoCo setup

// MuJoCo's default error handler waits for Enter and exits. Throw instead, as MuJoCo's own
// compiler does with its handler; XML and compile errors never get here, they come back through
// mj_loadXML's error buffer.
void ThrowMujocoError(const char* msg) {
  throw std::runtime_error(std::string("MuJoCo error: ") + msg);
}

void PrintMujocoWarning(const char* msg) { std::fprintf(stderr, "MuJoCo warning: %s\n", msg); }

class MujocoHandlers : public ::testing::Environment {
 public:
  void SetUp() override {
    mju_user_error = ThrowMujocoError;
    mju_user_warning = PrintMujocoWarning;
  }
  void TearDown() override {
    mju_user_error = nullptr;
    mju_user_warning = nullptr;
  }
};

[[maybe_unused]] const ::testing::Environment* const kMujocoHandlers =
    ::testing::AddGlobalTestEnvironment(new MujocoHandlers);

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;

// Compiles an MJCF file. On failure returns null; `message` receives the error, or on success any
// warning the compiler left in the buffer (normally empty).
ModelPtr LoadModel(const std::string& path, std::string* message) {
  char buffer[1000] = "";
  ModelPtr model(mj_loadXML(path.c_str(), nullptr, buffer, sizeof(buffer)));
  *message = buffer;
  return model;
}

// ---------------------------------------------------------------------------------------------
// Model comparison

// Collects the differences between two compiled models, one readable line per value.
class ModelDiff {
 public:
  // Real arrays of n rows with k values each: |ours - ref| <= kRelTolerance * max(1, |ref|).
  void Compare(const char* name, const mjtNum* ours, const mjtNum* ref, int n, int k = 1) {
    for (int i = 0; i < n * k; ++i) {
      const double a = ours[i];
      const double b = ref[i];
      if (a == b) continue;  // Also covers equal infinities.
      if (std::abs(a - b) <= kRelTolerance * std::max(1.0, std::abs(b))) continue;
      Add(name, i, k, a, b);
    }
  }

  // Integer and byte arrays must match exactly.
  void Compare(const char* name, const int* ours, const int* ref, int n, int k = 1) {
    CompareExact(name, ours, ref, n, k);
  }
  void Compare(const char* name, const mjtByte* ours, const mjtByte* ref, int n, int k = 1) {
    CompareExact(name, ours, ref, n, k);
  }

  // A single value (a size or an option), compared like one array element.
  template <typename T>
  void CompareScalar(const char* name, T ours, T ref) {
    const std::size_t before = differences_.size();
    Compare(name, &ours, &ref, 1, 1);
    if (differences_.size() > before) {
      std::string& line = differences_.back();
      line.erase(line.find("[0]"), 3);
    }
  }

  // Names of n objects of one type, in id order; unnamed objects compare as "".
  void CompareNames(const char* what, const mjModel& ours, const mjModel& ref, mjtObj type,
                    int n) {
    for (int i = 0; i < n; ++i) {
      const char* a = mj_id2name(&ours, type, i);
      const char* b = mj_id2name(&ref, type, i);
      const std::string name_a = a ? a : "";
      const std::string name_b = b ? b : "";
      if (name_a == name_b) continue;
      std::ostringstream line;
      line << what << " name[" << i << "]: ours \"" << name_a << "\", reference \"" << name_b
           << "\"";
      differences_.push_back(line.str());
    }
  }

  const std::vector<std::string>& differences() const { return differences_; }

 private:
  template <typename T>
  void CompareExact(const char* name, const T* ours, const T* ref, int n, int k) {
    for (int i = 0; i < n * k; ++i) {
      if (ours[i] != ref[i]) Add(name, i, k, ours[i], ref[i]);
    }
  }

  void Add(const char* name, int flat_index, int k, double ours, double ref) {
    std::ostringstream line;
    line.precision(17);
    line << name << "[" << flat_index / k << "]";
    if (k > 1) line << "[" << flat_index % k << "]";
    line << ": ours " << ours << ", reference " << ref;
    differences_.push_back(line.str());
  }

  std::vector<std::string> differences_;
};

// Compares everything in the compiled models that affects simulation. Visual-only data
// (materials, textures, colours, lights, cameras, geom groups) is deliberately left out.
std::vector<std::string> DiffModels(const mjModel& ours, const mjModel& ref) {
  ModelDiff diff;

#define BSAC_SIZE(field) diff.CompareScalar(#field, ours.field, ref.field)
  BSAC_SIZE(nq);
  BSAC_SIZE(nv);
  BSAC_SIZE(nu);
  BSAC_SIZE(na);
  BSAC_SIZE(nbody);
  BSAC_SIZE(njnt);
  BSAC_SIZE(ngeom);
  BSAC_SIZE(nsite);
  BSAC_SIZE(ntendon);
  BSAC_SIZE(nwrap);
  BSAC_SIZE(neq);
  BSAC_SIZE(npair);
  BSAC_SIZE(nexclude);
  BSAC_SIZE(nsensor);
  BSAC_SIZE(nmesh);
  BSAC_SIZE(nhfield);
  BSAC_SIZE(nmocap);
  // Memory sizes from <size>: they decide when a simulation runs out of stack or contacts.
  BSAC_SIZE(nstack);
  BSAC_SIZE(njmax);
  BSAC_SIZE(nconmax);
#undef BSAC_SIZE
  // Arrays are only comparable when the sizes agree.
  if (!diff.differences().empty()) return diff.differences();

  // Every scalar and vector field of mjOption.
#define X(type, name) diff.CompareScalar<type>("opt." #name, ours.opt.name, ref.opt.name);
  MJOPTION_SCALARS
#undef X
#define X(name, size) diff.Compare("opt." #name, ours.opt.name, ref.opt.name, size);
  MJOPTION_VECTORS
#undef X

#define BSAC_ARRAY(field, n, k) diff.Compare(#field, ours.field, ref.field, (n), (k))
  const int nq = ref.nq;
  const int nv = ref.nv;
  const int nu = ref.nu;
  const int nbody = ref.nbody;
  const int njnt = ref.njnt;
  const int ngeom = ref.ngeom;
  const int nsite = ref.nsite;
  const int ntendon = ref.ntendon;
  const int nwrap = ref.nwrap;
  const int neq = ref.neq;

  BSAC_ARRAY(qpos0, nq, 1);
  BSAC_ARRAY(qpos_spring, nq, 1);

  BSAC_ARRAY(body_parentid, nbody, 1);
  BSAC_ARRAY(body_rootid, nbody, 1);
  BSAC_ARRAY(body_weldid, nbody, 1);
  BSAC_ARRAY(body_mocapid, nbody, 1);
  BSAC_ARRAY(body_jntnum, nbody, 1);
  BSAC_ARRAY(body_jntadr, nbody, 1);
  BSAC_ARRAY(body_dofnum, nbody, 1);
  BSAC_ARRAY(body_dofadr, nbody, 1);
  BSAC_ARRAY(body_geomnum, nbody, 1);
  BSAC_ARRAY(body_geomadr, nbody, 1);
  BSAC_ARRAY(body_pos, nbody, 3);
  BSAC_ARRAY(body_quat, nbody, 4);
  BSAC_ARRAY(body_ipos, nbody, 3);
  BSAC_ARRAY(body_iquat, nbody, 4);
  BSAC_ARRAY(body_mass, nbody, 1);
  BSAC_ARRAY(body_subtreemass, nbody, 1);
  BSAC_ARRAY(body_inertia, nbody, 3);
  BSAC_ARRAY(body_invweight0, nbody, 2);

  BSAC_ARRAY(jnt_type, njnt, 1);
  BSAC_ARRAY(jnt_qposadr, njnt, 1);
  BSAC_ARRAY(jnt_dofadr, njnt, 1);
  BSAC_ARRAY(jnt_bodyid, njnt, 1);
  BSAC_ARRAY(jnt_limited, njnt, 1);
  BSAC_ARRAY(jnt_solref, njnt, mjNREF);
  BSAC_ARRAY(jnt_solimp, njnt, mjNIMP);
  BSAC_ARRAY(jnt_pos, njnt, 3);
  BSAC_ARRAY(jnt_axis, njnt, 3);
  BSAC_ARRAY(jnt_stiffness, njnt, 1);
  BSAC_ARRAY(jnt_range, njnt, 2);
  BSAC_ARRAY(jnt_margin, njnt, 1);

  BSAC_ARRAY(dof_bodyid, nv, 1);
  BSAC_ARRAY(dof_jntid, nv, 1);
  BSAC_ARRAY(dof_parentid, nv, 1);
  BSAC_ARRAY(dof_Madr, nv, 1);
  BSAC_ARRAY(dof_solref, nv, mjNREF);
  BSAC_ARRAY(dof_solimp, nv, mjNIMP);
  BSAC_ARRAY(dof_frictionloss, nv, 1);
  BSAC_ARRAY(dof_armature, nv, 1);
  BSAC_ARRAY(dof_damping, nv, 1);
  BSAC_ARRAY(dof_invweight0, nv, 1);
  BSAC_ARRAY(dof_M0, nv, 1);

  BSAC_ARRAY(geom_type, ngeom, 1);
  BSAC_ARRAY(geom_contype, ngeom, 1);
  BSAC_ARRAY(geom_conaffinity, ngeom, 1);
  BSAC_ARRAY(geom_condim, ngeom, 1);
  BSAC_ARRAY(geom_bodyid, ngeom, 1);
  BSAC_ARRAY(geom_dataid, ngeom, 1);
  BSAC_ARRAY(geom_priority, ngeom, 1);
  BSAC_ARRAY(geom_solmix, ngeom, 1);
  BSAC_ARRAY(geom_solref, ngeom, mjNREF);
  BSAC_ARRAY(geom_solimp, ngeom, mjNIMP);
  BSAC_ARRAY(geom_size, ngeom, 3);
  BSAC_ARRAY(geom_rbound, ngeom, 1);
  BSAC_ARRAY(geom_pos, ngeom, 3);
  BSAC_ARRAY(geom_quat, ngeom, 4);
  BSAC_ARRAY(geom_friction, ngeom, 3);
  BSAC_ARRAY(geom_margin, ngeom, 1);
  BSAC_ARRAY(geom_gap, ngeom, 1);
  BSAC_ARRAY(geom_fluid, ngeom, mjNFLUID);

  BSAC_ARRAY(site_bodyid, nsite, 1);
  BSAC_ARRAY(site_size, nsite, 3);
  BSAC_ARRAY(site_pos, nsite, 3);
  BSAC_ARRAY(site_quat, nsite, 4);

  BSAC_ARRAY(eq_type, neq, 1);
  BSAC_ARRAY(eq_obj1id, neq, 1);
  BSAC_ARRAY(eq_obj2id, neq, 1);
  BSAC_ARRAY(eq_active, neq, 1);
  BSAC_ARRAY(eq_solref, neq, mjNREF);
  BSAC_ARRAY(eq_solimp, neq, mjNIMP);
  BSAC_ARRAY(eq_data, neq, mjNEQDATA);

  BSAC_ARRAY(tendon_adr, ntendon, 1);
  BSAC_ARRAY(tendon_num, ntendon, 1);
  BSAC_ARRAY(tendon_limited, ntendon, 1);
  BSAC_ARRAY(tendon_solref_lim, ntendon, mjNREF);
  BSAC_ARRAY(tendon_solimp_lim, ntendon, mjNIMP);
  BSAC_ARRAY(tendon_solref_fri, ntendon, mjNREF);
  BSAC_ARRAY(tendon_solimp_fri, ntendon, mjNIMP);
  BSAC_ARRAY(tendon_range, ntendon, 2);
  BSAC_ARRAY(tendon_margin, ntendon, 1);
  BSAC_ARRAY(tendon_stiffness, ntendon, 1);
  BSAC_ARRAY(tendon_damping, ntendon, 1);
  BSAC_ARRAY(tendon_frictionloss, ntendon, 1);
  BSAC_ARRAY(tendon_lengthspring, ntendon, 1);
  BSAC_ARRAY(tendon_length0, ntendon, 1);
  BSAC_ARRAY(tendon_invweight0, ntendon, 1);
  BSAC_ARRAY(wrap_type, nwrap, 1);
  BSAC_ARRAY(wrap_objid, nwrap, 1);
  BSAC_ARRAY(wrap_prm, nwrap, 1);

  BSAC_ARRAY(actuator_trntype, nu, 1);
  BSAC_ARRAY(actuator_dyntype, nu, 1);
  BSAC_ARRAY(actuator_gaintype, nu, 1);
  BSAC_ARRAY(actuator_biastype, nu, 1);
  BSAC_ARRAY(actuator_trnid, nu, 2);
  BSAC_ARRAY(actuator_ctrllimited, nu, 1);
  BSAC_ARRAY(actuator_forcelimited, nu, 1);
  BSAC_ARRAY(actuator_actlimited, nu, 1);
  BSAC_ARRAY(actuator_dynprm, nu, mjNDYN);
  BSAC_ARRAY(actuator_gainprm, nu, mjNGAIN);
  BSAC_ARRAY(actuator_biasprm, nu, mjNBIAS);
  BSAC_ARRAY(actuator_ctrlrange, nu, 2);
  BSAC_ARRAY(actuator_forcerange, nu, 2);
  BSAC_ARRAY(actuator_actrange, nu, 2);
  BSAC_ARRAY(actuator_gear, nu, 6);
  BSAC_ARRAY(actuator_cranklength, nu, 1);
  BSAC_ARRAY(actuator_acc0, nu, 1);
  BSAC_ARRAY(actuator_length0, nu, 1);
  BSAC_ARRAY(actuator_lengthrange, nu, 2);
#undef BSAC_ARRAY

  // The task code looks objects up by name, and actuator order is the action order.
  diff.CompareNames("body", ours, ref, mjOBJ_BODY, nbody);
  diff.CompareNames("joint", ours, ref, mjOBJ_JOINT, njnt);
  diff.CompareNames("geom", ours, ref, mjOBJ_GEOM, ngeom);
  diff.CompareNames("site", ours, ref, mjOBJ_SITE, nsite);
  diff.CompareNames("tendon", ours, ref, mjOBJ_TENDON, ntendon);
  diff.CompareNames("actuator", ours, ref, mjOBJ_ACTUATOR, nu);

  return diff.differences();
}

// Formats at most kMaxReportedDifferences lines for a failure message.
std::string Describe(const std::vector<std::string>& differences) {
  std::ostringstream out;
  out << differences.size() << " difference(s):";
  for (std::size_t i = 0; i < differences.size() && i < kMaxReportedDifferences; ++i) {
    out << "\n  " << differences[i];
  }
  if (differences.size() > kMaxReportedDifferences) out << "\n  ...";
  return out.str();
}

// ---------------------------------------------------------------------------------------------
// Tests

class ModelFilesTest : public ::testing::TestWithParam<const char*> {};

TEST_P(ModelFilesTest, CompilesToReferenceModel) {
  if (!std::filesystem::is_directory(kReferenceDir)) {
    GTEST_SKIP() << "reference folder " << kReferenceDir << " is absent";
  }
  const std::string file = GetParam();

  std::string message;
  const ModelPtr ours = LoadModel(std::string(kAssetDir) + "/" + file, &message);
  ASSERT_NE(ours, nullptr) << "our " << file << " does not compile: " << message;
  EXPECT_EQ(message, "") << "our " << file << " compiles with a warning";
  const ModelPtr ref = LoadModel(std::string(kReferenceDir) + "/" + file, &message);
  ASSERT_NE(ref, nullptr) << "reference " << file << " does not compile: " << message;

  // Mesh or height-field geoms would need data files shipped with the model.
  for (int i = 0; i < ours->ngeom; ++i) {
    EXPECT_NE(ours->geom_type[i], mjGEOM_MESH) << file << ": geom " << i << " is a mesh";
    EXPECT_NE(ours->geom_type[i], mjGEOM_HFIELD) << file << ": geom " << i << " is an hfield";
  }

  const std::vector<std::string> differences = DiffModels(*ours, *ref);
  EXPECT_TRUE(differences.empty()) << file << " vs reference: " << Describe(differences);
}

INSTANTIATE_TEST_SUITE_P(GymTasks, ModelFilesTest,
                         ::testing::Values("hopper.xml", "walker2d.xml", "humanoid.xml",
                                           "half_cheetah.xml", "ant.xml", "swimmer.xml",
                                           "reacher.xml", "inverted_pendulum.xml",
                                           "inverted_double_pendulum.xml"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = info.param;
                           return name.substr(0, name.find('.'));
                         });

// Guards against a comparison that cannot fail: a perturbed copy must be reported.
TEST(ModelDiffTest, ReportsPerturbedCopy) {
  std::string message;
  const ModelPtr model = LoadModel(std::string(kAssetDir) + "/hopper.xml", &message);
  ASSERT_NE(model, nullptr) << message;

  const ModelPtr copy(mj_copyModel(nullptr, model.get()));
  ASSERT_NE(copy, nullptr);
  EXPECT_TRUE(DiffModels(*model, *copy).empty());

  // A changed gear: exactly one difference, naming the array, the index and both values.
  copy->actuator_gear[6 * 1 + 0] += 1.0;
  std::vector<std::string> differences = DiffModels(*copy, *model);
  ASSERT_EQ(differences.size(), 1u) << Describe(differences);
  EXPECT_EQ(differences[0], "actuator_gear[1][0]: ours 201, reference 200");
  copy->actuator_gear[6 * 1 + 0] -= 1.0;

  // A relative change just above the tolerance is reported, one just below is not.
  const double mass = model->body_mass[1];
  copy->body_mass[1] = mass * (1.0 + 1e-11);
  differences = DiffModels(*copy, *model);
  ASSERT_EQ(differences.size(), 1u) << Describe(differences);
  EXPECT_EQ(differences[0].rfind("body_mass[1]: ", 0), 0u) << differences[0];
  copy->body_mass[1] = mass * (1.0 + 1e-13);
  EXPECT_TRUE(DiffModels(*copy, *model).empty());
  copy->body_mass[1] = mass;

  // Integer fields and names are compared too.
  copy->jnt_limited[3] = !copy->jnt_limited[3];
  differences = DiffModels(*copy, *model);
  ASSERT_EQ(differences.size(), 1u) << Describe(differences);
  EXPECT_EQ(differences[0].rfind("jnt_limited[3]: ", 0), 0u) << differences[0];
  copy->jnt_limited[3] = model->jnt_limited[3];

  const char saved = copy->names[copy->name_jntadr[0]];
  copy->names[copy->name_jntadr[0]] = 'X';  // "rootx" becomes "Xootx".
  differences = DiffModels(*copy, *model);
  ASSERT_EQ(differences.size(), 1u) << Describe(differences);
  EXPECT_EQ(differences[0], "joint name[0]: ours \"Xootx\", reference \"rootx\"");
  copy->names[copy->name_jntadr[0]] = saved;

  // A size mismatch stops the comparison before any array is read.
  copy->nu -= 1;
  differences = DiffModels(*copy, *model);
  copy->nu += 1;
  ASSERT_FALSE(differences.empty());
  EXPECT_EQ(differences[0], "nu: ours 2, reference 3");
}

}  // namespace
