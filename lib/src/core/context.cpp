#include "surfrec/core/context.hpp"

#include "surfrec/core/error.hpp"

namespace surfrec {

void Context::throw_if_cancelled() const {
  if (cancelled()) throw Cancelled();
}

Context& null_context() {
  // Never cancelled: nobody holds a way to call request_cancel() on it except by misuse.
  static Context context;
  return context;
}

}  // namespace surfrec
