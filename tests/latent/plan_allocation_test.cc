// The plan loop must not allocate: counts global operator new calls during plan
// calls with J = 1 and J = 30 iterations; the counts must be equal (allocation, if
// any, happens per call in set-up, never per iteration).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "common/nn/prior_head.h"
#include "common/nn/world_model.h"
#include "common/latent/latent_planner.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace prism {
namespace {

long AllocationsPerPlanCall(Method method, int iterations, const char* task, bool clip) {
  PlannerConfig c;
  c.iterations = iterations;
  c.clip_actions = clip;
  WorldModelConfig wc = *WorldModelConfig::ForTask(task);
  WorldModel wm = *WorldModel::Random(wc, 1);
  PriorHeadConfig pc;
  pc.embed_dim = wc.embed_dim;
  pc.action_dim = wc.action_dim;
  PriorHead prior = *PriorHead::Random(pc, 2);
  auto planner = std::move(LatentPlanner::Create(method, c, &wm, &prior).value());
  EXPECT_TRUE(planner->SetActionBox(Eigen::VectorXf::Constant(wc.action_dim, -1.5f),
                                    Eigen::VectorXf::Constant(wc.action_dim, 1.5f)).ok());
  Eigen::VectorXf hist = Eigen::VectorXf::LinSpaced(wc.history * wc.embed_dim, -1, 1);
  Eigen::VectorXf goal = Eigen::VectorXf::Ones(wc.embed_dim), plan;
  EXPECT_TRUE(planner->Plan(hist, goal, 1, &plan).ok());  // warm-up sizes the buffers
  const long before = g_allocations.load();
  EXPECT_TRUE(planner->Plan(hist, goal, 2, &plan).ok());
  return g_allocations.load() - before;
}

TEST(PlanAllocation, NoAllocationPerIteration) {
  for (const char* task : {"pusht", "cube"}) {
    for (Method m : {Method::kMppi, Method::kPrismMppi, Method::kPrismCem, Method::kCem}) {
      for (bool clip : {false, true}) {
        const long one = AllocationsPerPlanCall(m, 1, task, clip);
        const long thirty = AllocationsPerPlanCall(m, 30, task, clip);
        EXPECT_EQ(one, thirty) << task << " " << MethodName(m) << " clip " << clip << ": allocations grow with iterations";
        EXPECT_LT(thirty, 40) << task << " " << MethodName(m) << " clip " << clip;
      }
    }
  }
}

}  // namespace
}  // namespace prism
