// hopperdem: the command line over the engine.
//   hopperdem run SCENARIO [--out DIR] [--set key.path=value]... [--checkpoint-every X]
//   hopperdem resume RUN_DIR                   go on with an interrupted run from its checkpoint
//   hopperdem check SCENARIO [--set ...]       validate and print the resolved settings
//   hopperdem shape SCENARIO [--out DIR]       the scenario's walls as STL files
//   hopperdem settings                         reference of every setting (Markdown)
//   hopperdem plot RUN_DIR                     pictures of a run (also at the end of `run`)
//   hopperdem reproduce [--figure ID]...       the paper's figures with a report
//   hopperdem sweep SCENARIO --vary KEY=SPEC... a grid of runs: sweep.csv, fits, pictures
//   hopperdem study clogging SCENARIO --orifice a,b,c [--clogs N]   avalanche statistics
// Each is a file in commands/; this file starts MPI, owns the stop signals and turns errors
// into exit codes (commands/command.hpp lists them).
#include <fmt/format.h>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <iostream>

#include "commands/command.hpp"
#include "hopperdem/errors.hpp"
#include "reproduce.hpp"

namespace {

// The one piece of process-wide state: which signal asked the run to stop. The first ends the
// current step and checkpoints; a second exits at once.
volatile std::sig_atomic_t received_signal = 0;

extern "C" void on_stop_signal(int signal_number) {
  if (received_signal != 0) _exit(128 + signal_number);
  received_signal = signal_number;
}

void install_stop_signals() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int stop_signal() { return received_signal; }

}  // namespace

int main(int argc, char** argv) {
  using namespace hopperdem::app;
  // Under mpirun every rank runs this; rank 0 alone prints and writes.
  hopperdem::MpiSession mpi(argc, argv);
  const hopperdem::Communicator& comm = hopperdem::Communicator::world();
  if (comm.rank() != 0) std::cout.setstate(std::ios::failbit);
  CLI::App app{"hopperdem: discrete element simulation of filling and discharge of 2D and 3D hoppers"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("hopperdem ") + HOPPERDEM_VERSION);
  const std::vector<Command> commands = declare_commands(app);
  CLI11_PARSE(app, argc, argv);
  const Command& given = *std::find_if(commands.begin(), commands.end(),
                                       [](const Command& command) { return command.subcommand->parsed(); });
  try {
    const std::filesystem::path self = std::filesystem::canonical("/proc/self/exe");
    const Context context{self, project_directory(self), comm, install_stop_signals, stop_signal};
    if (comm.parallel() && !given.under_mpirun)
      throw hopperdem::InputError(fmt::format("under mpirun ({} ranks) only 'hopperdem run', 'resume' and 'check' "
                                              "are available; run the others as one process",
                                              comm.size()));
    return given.run(context);
  } catch (const hopperdem::InputError& e) {  // the same on every rank: rank 0 says it
    if (comm.rank() == 0) std::cerr << "error: " << e.what() << '\n';
    return kBadInput;
  } catch (const hopperdem::SimulationError& e) {  // every rank stops with every rank's message
    if (comm.rank() == 0) std::cerr << "\nerror: " << e.what() << '\n';
    return kRunFailed;
  } catch (const hopperdem::OutputError& e) {  // rank 0's alone: the others must not wait for it
    std::cerr << "error: " << e.what() << '\n';
    comm.abort(kOutputFailed);
    return kOutputFailed;
  }
}
