#pragma once
// The Slurm job-array script of `agglo campaign --emit-slurm` (docs/validate.md): the runs of a
// campaign spread over a cluster, one array task per run, each task running
//   agglo campaign --manifest M --runs R [--collect C] [--flow-field F] --threads T --only NAME
// so that a task resumes its run from its checkpoint, skips it if finished and collects it, as the
// campaign does on one machine. All paths are absolute: the compute nodes must see them at the same
// place (a shared file system).
//
// Time limits: Slurm sends the batch shell SIGUSR1 `signal_lead_seconds` before the task's limit
// (#SBATCH --signal=B:USR1@LEAD); the script passes it on as SIGTERM, the run writes a checkpoint
// and stops, and the task, if `requeue`, puts itself back in the queue (scontrol requeue) to
// continue. A SIGTERM from scancel is passed on the same way but never requeues.
#include <filesystem>
#include <string>
#include <vector>

namespace agglo::tools {

struct SlurmArray {
  std::filesystem::path program;     // the agglo executable
  std::filesystem::path manifest;
  std::filesystem::path runs;
  std::filesystem::path collect;     // may be empty
  std::filesystem::path flow_field;  // may be empty
  std::vector<std::string> names;    // the runs, one per array task, in this order
  int threads = 2;                   // --cpus-per-task and the runs' --threads
  std::string time_limit;            // Slurm's --time, as given (checked by slurm_time_seconds)
  std::string partition, account;    // may be empty
  long long signal_lead_seconds = 600;
  bool requeue = false;
  std::string version;               // the agglo version that wrote the script
};

// Seconds of a Slurm time limit: "MM", "MM:SS", "HH:MM:SS", "D-HH", "D-HH:MM", "D-HH:MM:SS".
// Throws std::invalid_argument saying what is allowed.
long long slurm_time_seconds(const std::string& value);

// True for a Slurm partition or account name this script may carry ([A-Za-z0-9._-]+).
bool valid_slurm_name(const std::string& value);

// A POSIX shell word that stands for `value` exactly ('...' with ' written as '\'').
std::string shell_quoted(const std::string& value);

// The job-array script.
std::string slurm_array_script(const SlurmArray& array);

}  // namespace agglo::tools
