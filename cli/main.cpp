#include <iostream>

#include "app.h"
#include "core/allocator.h"

int main(int argc, char** argv) {
  mocarc::keep_freed_memory();
  return mocarc::cli::run(argc, argv, std::cout, std::cerr);
}
