// Which (shape, D) groups of field maps the report draws first, and as which of the paper's
// figures: the paper maps L/d = 3.3 at D = 54 mm (Figs. 6, 7, S1) and L/d = 2.5 and 4.0 at
// D = 60 mm (Figs. S2, S3), and no sphere, while a campaign's groups in key order start with its
// spheres. A limit of six groups must not fill up with sphere maps before the paper's cases.
#include <gtest/gtest.h>

#include <vector>

#include "reports/field_map_grid.hpp"

namespace silo::reports {
namespace {

std::vector<ShapeInfo> paper_shapes() {
    std::vector<ShapeInfo> shapes(4);
    shapes[0].label = "sphere";
    shapes[0].is_sphere = true;
    shapes[1].label = "rod2.5";
    shapes[1].aspect_ratio = 2.5;
    shapes[2].label = "rod3.3";
    shapes[2].aspect_ratio = 3.3;
    shapes[3].label = "rod4";
    shapes[3].aspect_ratio = 4.0;
    return shapes;
}

// Groups of the paper's matrix: spheres and L/d = 3.3 at six orifices, the other rods at 60 mm.
MapRunGroups paper_groups() {
    MapRunGroups groups;
    static const RunData run;
    for (double D : {42.0, 48.0, 54.0, 60.0, 70.0, 80.0}) {
        groups[{0, D}][0.0] = &run;
        groups[{2, D}][0.0] = &run;
    }
    groups[{1, 60.0}][0.0] = &run;
    groups[{3, 60.0}][0.0] = &run;
    return groups;
}

TEST(MapOrder, ThePapersCasesComeFirstThenTheOrificeOfFigs8To10ThenRodsBeforeSpheres) {
    const std::vector<MapGroupKey> order = drawing_order(paper_groups(), paper_shapes());
    ASSERT_EQ(order.size(), 14u);
    const std::vector<MapGroupKey> first = {{2, 54.0}, {1, 60.0}, {3, 60.0}, {2, 60.0}, {0, 60.0}, {2, 42.0}};
    EXPECT_EQ(std::vector<MapGroupKey>(order.begin(), order.begin() + 6), first);
    // The spheres' other orifices come last, in increasing D.
    const std::vector<MapGroupKey> last = {{0, 42.0}, {0, 48.0}, {0, 54.0}, {0, 70.0}, {0, 80.0}};
    EXPECT_EQ(std::vector<MapGroupKey>(order.end() - 5, order.end()), last);
}

TEST(MapOrder, ACampaignWithoutThePapersCasesKeepsEveryGroup) {
    MapRunGroups groups;
    static const RunData run;
    groups[{0, 30.0}][0.0] = &run;
    groups[{2, 36.0}][0.0] = &run;
    groups[{0, 36.0}][0.0] = &run;
    const std::vector<MapGroupKey> order = drawing_order(groups, paper_shapes());
    const std::vector<MapGroupKey> want = {{2, 36.0}, {0, 30.0}, {0, 36.0}};
    EXPECT_EQ(order, want);
}

TEST(MapOrder, EachMapIsNamedAfterThePapersFigureOfItsCaseOrNone) {
    const std::vector<ShapeInfo> shapes = paper_shapes();
    EXPECT_EQ(paper_map_figure(shapes[2], 54.0, "phi"), "Fig. 6");
    EXPECT_EQ(paper_map_figure(shapes[2], 54.0, "speed"), "Fig. 7");
    EXPECT_EQ(paper_map_figure(shapes[2], 54.0, "o_zz"), "Fig. S1a");
    EXPECT_EQ(paper_map_figure(shapes[2], 54.0, "s"), "Fig. S1b");
    EXPECT_EQ(paper_map_figure(shapes[1], 60.0, "phi"), "Fig. S2a");
    EXPECT_EQ(paper_map_figure(shapes[3], 60.0, "speed"), "Fig. S3b");
    // Not the paper's: L/d = 3.3 at another orifice, the supplement's rods' orientation, spheres.
    EXPECT_EQ(paper_map_figure(shapes[2], 60.0, "phi"), "");
    EXPECT_EQ(paper_map_figure(shapes[1], 60.0, "o_zz"), "");
    EXPECT_EQ(paper_map_figure(shapes[0], 54.0, "phi"), "");
}

}  // namespace
}  // namespace silo::reports
