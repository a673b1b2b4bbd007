#pragma once
// One function per `deepaat` subcommand: argc/argv start at the command
// name. Each returns the process exit code; deepaat::Error is caught in main.
namespace deepaat {

int RunDatabaseInfo(int argc, char** argv);
int RunMapper(int argc, char** argv);
int RunPredict(int argc, char** argv);
int RunSimulate(int argc, char** argv);
int RunLabel(int argc, char** argv);
int RunEvaluate(int argc, char** argv);
int RunBundleAdjuster(int argc, char** argv);
int RunTrain(int argc, char** argv);
int RunConvertWeights(int argc, char** argv);

}  // namespace deepaat
