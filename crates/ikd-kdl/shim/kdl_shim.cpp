// C entry points over Orocos KDL for ikd's benchmark: a KDL::Chain built segment by segment
// the way kdl_parser builds one from a URDF, its Jacobian (ChainJntToJacSolver), tip frame
// (ChainFkSolverPos_recursive) and weighted DLS velocity step (ChainIkSolverVel_wdls). Every
// KDL object and buffer is made once in ikd_kdl_new, so a timed call allocates nothing that
// KDL itself does not. No C++ exception crosses these functions.

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <cstddef>
#include <memory>
#include <new>

namespace {

struct Peer {
    explicit Peer(const KDL::Chain& c)
        : chain(c),
          jacobian_solver(chain),
          fk_solver(chain),
          q(chain.getNrOfJoints()),
          qdot(chain.getNrOfJoints()),
          jacobian(chain.getNrOfJoints()) {}

    KDL::Chain chain;
    KDL::ChainJntToJacSolver jacobian_solver;
    KDL::ChainFkSolverPos_recursive fk_solver;
    std::unique_ptr<KDL::ChainIkSolverVel_wdls> wdls;
    KDL::JntArray q;
    KDL::JntArray qdot;
    KDL::Jacobian jacobian;

    void load(const double* values) {
        for (unsigned i = 0; i < q.rows(); ++i) q(i) = values[i];
    }
};

// Segment i's frame in its parent's (the URDF joint origin): p, then R row-major.
KDL::Frame frame_at(const double* f) {
    return KDL::Frame(KDL::Rotation(f[3], f[4], f[5], f[6], f[7], f[8], f[9], f[10], f[11]),
                      KDL::Vector(f[0], f[1], f[2]));
}

}  // namespace

extern "C" {

// Segment types, as the URDF joint types map to KDL's.
enum { IKD_KDL_FIXED = 0, IKD_KDL_REVOLUTE = 1, IKD_KDL_PRISMATIC = 2 };

// n segments: types[i], frames[12 i ..] (origin in the parent segment's frame: p, then R
// row-major), axes[3 i ..] (the joint axis in the segment's own frame, as URDF gives it).
// Each becomes KDL::Segment(Joint(origin.p, origin.M * axis, RotAxis | TransAxis | Fixed),
// origin). eps and lambda configure ChainIkSolverVel_wdls. Null on failure.
void* ikd_kdl_new(size_t n, const int* types, const double* frames, const double* axes,
                  double eps, double lambda) {
    try {
        KDL::Chain chain;
        for (size_t i = 0; i < n; ++i) {
            KDL::Frame origin = frame_at(frames + 12 * i);
            KDL::Vector axis = origin.M * KDL::Vector(axes[3 * i], axes[3 * i + 1], axes[3 * i + 2]);
            switch (types[i]) {
                case IKD_KDL_FIXED:
                    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::Fixed), origin));
                    break;
                case IKD_KDL_REVOLUTE:
                    chain.addSegment(
                        KDL::Segment(KDL::Joint(origin.p, axis, KDL::Joint::RotAxis), origin));
                    break;
                case IKD_KDL_PRISMATIC:
                    chain.addSegment(
                        KDL::Segment(KDL::Joint(origin.p, axis, KDL::Joint::TransAxis), origin));
                    break;
                default:
                    return nullptr;
            }
        }
        auto peer = std::make_unique<Peer>(chain);
        peer->wdls = std::make_unique<KDL::ChainIkSolverVel_wdls>(peer->chain, eps, 150);
        peer->wdls->setLambda(lambda);
        return peer.release();
    } catch (...) {
        return nullptr;
    }
}

unsigned ikd_kdl_joints(const void* handle) {
    return static_cast<const Peer*>(handle)->chain.getNrOfJoints();
}

// qdot = ChainIkSolverVel_wdls::CartToJnt(q, twist): twist = (v, w) in base axes, tip origin.
// Returns KDL's code (0 or E_CONVERGE_PINV_SINGULAR = 100 succeed).
int ikd_kdl_cart_to_jnt(void* handle, const double* q, const double* twist, double* qdot) {
    auto* peer = static_cast<Peer*>(handle);
    peer->load(q);
    KDL::Twist v(KDL::Vector(twist[0], twist[1], twist[2]),
                 KDL::Vector(twist[3], twist[4], twist[5]));
    int code = peer->wdls->CartToJnt(peer->q, v, peer->qdot);
    for (unsigned i = 0; i < peer->qdot.rows(); ++i) qdot[i] = peer->qdot(i);
    return code;
}

// The 6 x n Jacobian at q (rows v then w, base axes, tip origin), column-major into jac.
int ikd_kdl_jacobian(void* handle, const double* q, double* jac) {
    auto* peer = static_cast<Peer*>(handle);
    peer->load(q);
    int code = peer->jacobian_solver.JntToJac(peer->q, peer->jacobian);
    for (unsigned c = 0; c < peer->jacobian.columns(); ++c)
        for (unsigned r = 0; r < 6; ++r) jac[6 * c + r] = peer->jacobian(r, c);
    return code;
}

// The tip frame at q: p, then R row-major, into frame[12].
int ikd_kdl_tip(void* handle, const double* q, double* frame) {
    auto* peer = static_cast<Peer*>(handle);
    peer->load(q);
    KDL::Frame tip;
    int code = peer->fk_solver.JntToCart(peer->q, tip);
    for (int i = 0; i < 3; ++i) frame[i] = tip.p(i);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) frame[3 + 3 * r + c] = tip.M(r, c);
    return code;
}

void ikd_kdl_free(void* handle) { delete static_cast<Peer*>(handle); }

}  // extern "C"
