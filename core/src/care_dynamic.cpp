// The CARE solver instantiated for every other size, on dynamic types.
// One size per translation unit (care_internal.hpp says why).
#include "care_steps.hpp"

namespace ctol::care_detail {

template LqrDesign solve<Eigen::Dynamic, Eigen::Dynamic>(const ConstMatrixRef& A,
                                                         const ConstMatrixRef& B,
                                                         const ConstMatrixRef& Q,
                                                         const ConstMatrixRef& R);

}  // namespace ctol::care_detail
