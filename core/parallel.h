#pragma once
/// How core/ runs a loop over robots on several threads without creating any itself.
///
/// A ParallelFor runs body(begin, end) over contiguous chunks covering [0, n) and returns when
/// every chunk is done. core/ only uses it for loops whose iterations write disjoint per-robot
/// entries and read shared inputs, and it merges any reduction serially in index order, so the
/// results are bit-identical for every split and every thread count.
///
/// Nothing here allocates: the body is passed as a RangeBody (a non-owning function_ref to the
/// caller's lambda) and the executor is a function pointer with a context pointer (Box2D's
/// b2TaskCallback / userContext), so a step can run without touching the heap.
#include <type_traits>
#include <utility>

namespace rt {

/// A non-owning reference to a callable `void(int begin, int end)`. It must not outlive the
/// callable: pass it down a call, never store it.
class RangeBody {
 public:
  template <class F, class = std::enable_if_t<!std::is_same_v<std::remove_cvref_t<F>, RangeBody> &&
                                              std::is_invocable_v<F&, int, int>>>
  RangeBody(F&& body)  // NOLINT(google-explicit-constructor): lambdas convert implicitly
      : object_(const_cast<void*>(static_cast<const void*>(&body))),
        call_([](void* object, int begin, int end) {
          (*static_cast<std::remove_reference_t<F>*>(object))(begin, end);
        }) {}

  void operator()(int begin, int end) const { call_(object_, begin, end); }

 private:
  void* object_;
  void (*call_)(void* object, int begin, int end);
};

/// An executor of range loops: `run(context, n, body)` must call body over chunks covering
/// [0, n) and return when all are done. A default-constructed ParallelFor runs serially.
struct ParallelFor {
  using Run = void (*)(void* context, int n, RangeBody body);
  void* context = nullptr;
  Run run = nullptr;

  void operator()(int n, RangeBody body) const {
    if (run)
      run(context, n, body);
    else if (n > 0)
      body(0, n);
  }
};

/// Runs the whole range on the calling thread.
inline constexpr ParallelFor SerialFor{};

}  // namespace rt
