// The module loader (app/common/module_loader.h): found in $REGIONTRACK_MODULE_DIR, or a
// ModuleError that names the file and says why.
#include "app/common/module_loader.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli_util.h"

namespace {

namespace fs = std::filesystem;

class ModuleLoaderTest : public rt::test::TempDirTest {
 protected:
  ModuleLoaderTest() : TempDirTest("regiontrack_modules_") {}
  void TearDown() override {
    ::unsetenv("REGIONTRACK_MODULE_DIR");
    TempDirTest::TearDown();
  }
  /// The ModuleError's message of loading `file`'s `symbol` from `dir`.
  static std::string ErrorOf(const fs::path& dir, const std::string& file, const char* symbol) {
    ::setenv("REGIONTRACK_MODULE_DIR", dir.c_str(), 1);
    try {
      rt::LoadModuleSymbol(file, symbol, false, "the test module");
    } catch (const rt::ModuleError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(ModuleLoaderTest, AMissingModuleNamesTheFileAndWhereItWasLookedFor) {
  const std::string message = ErrorOf(dir_, "regiontrack_nothing.so", "factory");
  EXPECT_NE(message.find("the test module"), std::string::npos) << message;
  EXPECT_NE(message.find((dir_ / "regiontrack_nothing.so").string()), std::string::npos) << message;
  EXPECT_NE(message.find("not found"), std::string::npos) << message;
}

TEST_F(ModuleLoaderTest, AFileThatIsNoSharedObjectIsRefusedWithTheLoadersReason) {
  std::ofstream(dir_ / "regiontrack_garbage.so") << "not an ELF file";
  const std::string message = ErrorOf(dir_, "regiontrack_garbage.so", "factory");
  EXPECT_NE(message.find("cannot load the test module (" +
                         (dir_ / "regiontrack_garbage.so").string() + "): "),
            std::string::npos)
      << message;
}

TEST_F(ModuleLoaderTest, AModuleDirectoryThatIsNoDirectoryIsAnErrorNamingTheVariable) {
  // set but empty, missing or a file: never passed over for the default places
  std::ofstream(dir_ / "file") << "x";
  for (const fs::path& bad : {fs::path(), dir_ / "missing", dir_ / "file"}) {
    const std::string message = ErrorOf(bad, "regiontrack_osmesa.so", "factory");
    EXPECT_EQ(message, "environment variable REGIONTRACK_MODULE_DIR='" + bad.string() +
                           "': must name an existing directory (unset it for the default)");
  }
}

#ifdef REGIONTRACK_MODULE_BUILD_DIR
TEST_F(ModuleLoaderTest, FindsTheRendererModuleAndItsFactory) {
  ::setenv("REGIONTRACK_MODULE_DIR", REGIONTRACK_MODULE_BUILD_DIR, 1);
  EXPECT_NE(rt::LoadModuleSymbol("regiontrack_osmesa.so", "regiontrack_create_frame_renderer",
                                 false, "the OSMesa renderer"),
            nullptr);
  // a module without the symbol: named, with the symbol
  const std::string message =
      ErrorOf(REGIONTRACK_MODULE_BUILD_DIR, "regiontrack_osmesa.so", "no_such_factory");
  EXPECT_NE(message.find("has no no_such_factory"), std::string::npos) << message;
}
#endif

}  // namespace
