// ctrsense-cli: the headless tool. All the work is in cli.cpp (ctr::cli::run).
#include <cstdio>
#include <iostream>

#include "cli.h"

int main(int argc, char** argv) {
    // run() is noexcept and reports its own errors as one line; the guard keeps the promise
    // "never an uncaught exception" should run() ever lose its noexcept.
    try {
        return ctr::cli::run(argc, argv, std::cout, std::cerr);
    } catch (...) {
        std::fputs("ctrsense-cli: internal error\n", stderr);
        return ctr::cli::kExitRuntime;
    }
}
