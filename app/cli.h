/* app/cli.h: the mft command's subcommands and shared helpers. */
#ifndef MFT_APP_CLI_H
#define MFT_APP_CLI_H

/* Exit codes of every subcommand. */
enum { EXIT_OK = 0, EXIT_FAILURE_RUN = 1, EXIT_USAGE = 2 };

int cmd_run(int argc, char **argv);

/* Prints "mft: <message>" to standard error. */
void cli_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif
