#include "chutelab/core/command.hpp"

#include <exception>
#include <new>
#include <ostream>

#include "chutelab/core/error.hpp"

namespace chutelab {

int run_command(std::string_view command, const std::function<void()>& body, std::ostream& err) {
  std::string prefix = "chutelab";
  if (!command.empty()) prefix.append(" ").append(command);
  try {
    body();
    return kExitOk;
  } catch (const UserError& e) {
    err << prefix << ": error: " << e.what() << "\n";
    return kExitUserError;
  } catch (const std::bad_alloc&) {
    err << prefix << ": error: out of memory\n";
    return kExitUserError;
  } catch (const std::exception& e) {
    err << prefix << ": internal error: " << e.what() << " (please report this)\n";
    return kExitInternalError;
  } catch (...) {
    err << prefix << ": internal error: unknown exception (please report this)\n";
    return kExitInternalError;
  }
}

}  // namespace chutelab
