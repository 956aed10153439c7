#include "tools/slurm_script.hpp"

#include <regex>
#include <sstream>
#include <stdexcept>

namespace agglo::tools {

long long slurm_time_seconds(const std::string& value) {
  static const std::regex no_days(R"((\d+)(?::(\d+))?(?::(\d+))?)");
  static const std::regex days(R"((\d+)-(\d+)(?::(\d+))?(?::(\d+))?)");
  const auto number = [](const std::ssub_match& m) { return m.matched ? std::stoll(m.str()) : 0LL; };
  const auto too_long = [](const std::ssub_match& m) { return m.matched && m.length() > 6; };
  std::smatch m;
  long long seconds = 0;
  if (std::regex_match(value, m, days)) {
    for (std::size_t i = 1; i < m.size(); ++i)
      if (too_long(m[i])) throw std::invalid_argument("a Slurm time limit with fields of at most 6 digits");
    if (m[3].matched && number(m[3]) > 59) throw std::invalid_argument("minutes 0 to 59 in D-HH:MM[:SS]");
    if (m[4].matched && number(m[4]) > 59) throw std::invalid_argument("seconds 0 to 59 in D-HH:MM:SS");
    if (number(m[2]) > 23) throw std::invalid_argument("hours 0 to 23 after the days (D-HH...)");
    seconds = ((number(m[1]) * 24 + number(m[2])) * 60 + number(m[3])) * 60 + number(m[4]);
  } else if (std::regex_match(value, m, no_days)) {
    for (std::size_t i = 1; i < m.size(); ++i)
      if (too_long(m[i])) throw std::invalid_argument("a Slurm time limit with fields of at most 6 digits");
    if (m[3].matched) {  // HH:MM:SS
      if (number(m[2]) > 59 || number(m[3]) > 59) throw std::invalid_argument("minutes and seconds 0 to 59 in HH:MM:SS");
      seconds = (number(m[1]) * 60 + number(m[2])) * 60 + number(m[3]);
    } else {  // MM or MM:SS
      if (m[2].matched && number(m[2]) > 59) throw std::invalid_argument("seconds 0 to 59 in MM:SS");
      seconds = number(m[1]) * 60 + number(m[2]);
    }
  } else {
    throw std::invalid_argument("a Slurm time limit: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS");
  }
  if (seconds <= 0) throw std::invalid_argument("a time limit longer than zero");
  return seconds;
}

bool valid_slurm_name(const std::string& value) {
  static const std::regex name("[A-Za-z0-9._-]+");
  return std::regex_match(value, name);
}

std::string shell_quoted(const std::string& value) {
  std::string out = "'";
  for (char c : value) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

namespace {

void header(std::ostream& out, const SlurmArray& a) {
  out << "#!/bin/bash\n"
      << "# The DNS-DEM campaign " << a.manifest.string() << " on Slurm, one array task per run\n"
      << "# (written by `agglo campaign --emit-slurm`, agglo " << a.version << ").\n"
      << "#   sbatch THIS_FILE                 every run; submitting it again continues the campaign:\n"
      << "#                                    finished runs are skipped, interrupted ones continue\n"
      << "#                                    from their checkpoints\n"
      << "#   sbatch --array=2,5 THIS_FILE     the runs of those tasks (task i: the i-th name below)\n"
      << "#   scancel --batch --signal=TERM J  stop task J: its run checkpoints, nothing is requeued\n"
      << "# Slurm signals the task " << a.signal_lead_seconds
      << " s before its time limit: the run checkpoints and stops"
      << (a.requeue ? ",\n# and the task requeues itself to continue.\n" : ";\n# submit again to continue.\n")
      << "#SBATCH --job-name=agglo-campaign\n"
      << "#SBATCH --array=0-" << a.names.size() - 1 << "\n"
      << "#SBATCH --nodes=1\n"
      << "#SBATCH --ntasks=1\n"
      << "#SBATCH --cpus-per-task=" << a.threads << "\n"
      << "#SBATCH --time=" << a.time_limit << "\n"
      << "#SBATCH --signal=B:USR1@" << a.signal_lead_seconds << "\n"
      << "#SBATCH --output=" << (a.runs / "slurm-%A_%a.out").string() << "\n"
      << "#SBATCH --open-mode=append\n";
  if (a.requeue) out << "#SBATCH --requeue\n";
  if (!a.partition.empty()) out << "#SBATCH --partition=" << a.partition << "\n";
  if (!a.account.empty()) out << "#SBATCH --account=" << a.account << "\n";
}

void body(std::ostream& out, const SlurmArray& a) {
  out << "set -u\n"
      << "runs=(";
  for (std::size_t i = 0; i < a.names.size(); ++i) out << (i ? " " : "") << shell_quoted(a.names[i]);
  out << ")\n"
      << "task=${SLURM_ARRAY_TASK_ID:-}\n"
      << "if ! [[ \"$task\" =~ ^[0-9]+$ ]] || (( task >= ${#runs[@]} )); then\n"
      << "  echo \"agglo campaign: SLURM_ARRAY_TASK_ID = '${task}' names no run (0 to $(( ${#runs[@]} - 1 )));"
         " submit this script with sbatch\" >&2\n"
      << "  exit 2\n"
      << "fi\n"
      << "run=${runs[$task]}\n"
      << "requeue=0\n"
      << shell_quoted(a.program.string()) << " campaign --manifest " << shell_quoted(a.manifest.string())
      << " --runs " << shell_quoted(a.runs.string());
  if (!a.collect.empty()) out << " --collect " << shell_quoted(a.collect.string());
  if (!a.flow_field.empty()) out << " --flow-field " << shell_quoted(a.flow_field.string());
  out << " \\\n    --threads \"${SLURM_CPUS_PER_TASK:-" << a.threads << "}\" --only \"$run\" &\n"
      << "child=$!\n"
      << "trap '" << (a.requeue ? "requeue=1; " : "") << "kill -TERM $child' USR1  # the time limit is near\n"
      << "trap 'kill -TERM $child' TERM INT  # scancel: checkpoint and stop\n"
      << "while :; do\n"
      << "  wait \"$child\"; status=$?\n"
      << "  kill -0 \"$child\" 2>/dev/null || break  # a trapped signal ended the wait, not the run\n"
      << "done\n"
      << "if (( status == 130 && requeue )); then\n"
      << "  echo \"agglo campaign: $run checkpointed before the time limit; requeued to continue\"\n"
      << "  scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${task}\"\n"
      << "fi\n"
      << "exit \"$status\"\n";
}

}  // namespace

std::string slurm_array_script(const SlurmArray& array) {
  if (array.names.empty()) throw std::invalid_argument("a Slurm array needs at least one run");
  std::ostringstream out;
  header(out, array);
  body(out, array);
  return out.str();
}

}  // namespace agglo::tools
